// robotlink/safety_limiter.h — every robot target passes through here before it is sent.
//
// Each step takes the desired camera pose (base frame, optical centre) and either emits a
// target that satisfies every limit or holds at the last emitted one with a reason:
//  - stale input: the head pose behind the target is older than stale_input_ms (or none yet);
//  - speed: the step towards the desired pose is cut to max_step_* and max_*_speed·dt, both
//    scaled down as the Jacobian condition number goes from the slowdown to the hold value;
//  - workspace box and minimum horizontal distance from the J1 axis (hold, not clamp);
//  - reachability and joint limits through the IK (nearest in-limit solution to the last one);
//  - joint speeds: a step that would need more than joint_speed_fraction of a joint's maximum
//    speed is shortened, and held if even a short step would;
//  - singularity: condition number ≥ hold value or |J5| < wrist margin holds, unless the step
//    moves away from the singularity.
// One thread (the robot loop); no allocation, no locks, no I/O in step().
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "core/pose.h"
#include "core/result.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/robotlink_config.h"

namespace periscope::robotlink {

// The codes are the hold_reason_code column of robot_target.csv; never renumber.
enum class HoldReason : std::uint8_t {
  kNone = 0,
  kNoInput = 1,
  kStaleInput = 2,
  kOutsideWorkspace = 3,
  kTooCloseToBase = 4,
  kUnreachable = 5,
  kJointLimits = 6,
  kJointSpeed = 7,
  kSingularity = 8,
  // Set by the robot loop (teleop/robot_loop.h), not the limiter: the operator could not see
  // (video stall) or let go of the hold-to-run enable. The arm is commanded to hold.
  kVideoStall = 9,
  kEnableReleased = 10,
};
std::string_view holdReasonName(HoldReason reason);  // "stale input", for logs and the HUD

struct LimitedTarget {
  core::Pose camera;  // T_base_camera to send; time_ns = the step's now_ns
  JointsRad joints;   // the IK solution the robot is expected to take
  bool hold = false;  // true: camera/joints are the previous target, unchanged
  HoldReason reason = HoldReason::kNone;
  double speed_scale = 1.0;  // < 1 while slowed near a singularity
  double condition_number = 0.0;
};

class SafetyLimiter {
 public:
  // Validates the configuration with validate(SafetyConfig) (its texts, one per problem,
  // joined by "; ") and the start joints (within limits; the start camera pose inside the box);
  // errors name the key.
  static core::Result<SafetyLimiter> create(const SafetyConfig& config,
                                            const Eigen::Isometry3d& T_flange_camera,
                                            const JointsRad& start_joints);

  // `desired` may be empty (no head pose yet). `input_time_ns` is when the head pose behind
  // `desired` was measured; `now_ns` is this step's time on core::Clock.
  LimitedTarget step(const std::optional<core::Pose>& desired, core::TimestampNs input_time_ns,
                     core::TimestampNs now_ns);

  const LimitedTarget& last() const { return last_; }
  const SafetyConfig& config() const { return config_; }

 private:
  SafetyLimiter() = default;
  LimitedTarget hold(HoldReason reason, core::TimestampNs now_ns);
  double speedScale(double condition) const;
  HoldReason checkPlace(const Eigen::Vector3d& p_mm) const;

  SafetyConfig config_;
  Eigen::Isometry3d T_flange_camera_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_flange_ = Eigen::Isometry3d::Identity();
  LimitedTarget last_;
  std::optional<core::TimestampNs> last_step_ns_;
};

}  // namespace periscope::robotlink
