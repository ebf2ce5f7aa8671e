// teleop/robot_loop.h — the pose thread: head pose -> predictor -> mapping -> safety limiter
// -> controller link, at the pose source's rate (500 Hz by default).
//
// Threads: the loop owns its thread, the pose source, the predictor, the mapping and the
// limiter. command() and emergencyStop() may be called from any thread; takeStatus() from one
// consumer thread (the render loop's HUD). The loop writes every head sample into
// `head_history` (read by the render thread for reprojection) and publishes every recentre as
// the head pose that now maps to home, so the render thread's own mapping stays identical.
//
// Safety: the loop starts disengaged: the robot holds until kEngage. emergencyStop() commands
// the hold through the link on the caller's own thread, before it returns (it waits for
// neither this loop nor the render loop), and latches until kReleaseStop. One mutex orders
// the link calls: once emergencyStop() returns, no target reaches the link until the stop is
// released (the mutex is never held across I/O: the link calls only hand over a slot). While
// engaged every target passes the safety limiter; a hold keeps the last target. On exit
// (destructor) the link is told to hold.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/bounded_queue.h"
#include "core/latest_value.h"
#include "core/pose_history.h"
#include "core/telemetry.h"
#include "robotlink/robot_link.h"
#include "robotlink/safety_limiter.h"
#include "teleop/head_mapping.h"
#include "teleop/operator_command.h"
#include "tracking/pose_predictor.h"
#include "tracking/pose_source.h"

namespace periscope::app::run {

struct RobotLoopStatus {
  bool engaged = false;
  bool emergency_stop = false;
  bool hold = true;
  robotlink::HoldReason hold_reason = robotlink::HoldReason::kNoInput;
  double horizon_ms = 0;
  double condition_number = 0;
  core::TimestampNs last_head_ns = 0;
  core::TimestampNs estop_ns = 0;  // when the emergency stop was commanded (0: never)
  std::uint64_t estop_count = 0;   // emergency stops commanded (every press counts)
  std::uint64_t head_samples = 0;
  std::uint64_t targets_sent = 0;
  std::uint64_t targets_refused = 0;  // by the link's own validation
  core::Pose camera_target;           // base frame, optical centre
};

struct RobotLoopParts {
  std::unique_ptr<tracking::PoseSource> source;
  tracking::PredictionConfig prediction;
  tracking::MappingConfig mapping;
  robotlink::SafetyConfig safety;
  bool prediction_enabled = true;
  double loop_rate_hz = 500;
};

class RobotLoop {
 public:
  // `link`, `head_history`, `recentres` and the telemetry streams (nullable) must outlive the
  // loop. Errors: invalid mapping or safety configuration.
  static core::Result<std::unique_ptr<RobotLoop>> start(RobotLoopParts parts,
                                                        robotlink::RobotLink& link,
                                                        core::PoseHistory& head_history,
                                                        core::LatestValue<core::Pose>& recentres,
                                                        core::TelemetryStream* head_pose_csv,
                                                        core::TelemetryStream* robot_target_csv);
  ~RobotLoop();
  RobotLoop(const RobotLoop&) = delete;
  RobotLoop& operator=(const RobotLoop&) = delete;

  void command(OperatorCommand c);  // any thread; never blocks (kEmergencyStop: see below)
  // Any thread. Latches the stop and commands the hold through the link now; `event_ns` is
  // when the input arrived (kept for the status). Never waits on I/O.
  void emergencyStop(core::TimestampNs event_ns);
  bool takeStatus(RobotLoopStatus& out);  // one consumer thread
  const tracking::HeadToRobotMapping& initialMapping() const { return initial_mapping_; }
  // The pose source's description ("openhmd: Rift (DK2)"); fixed at start, any thread.
  const std::string& poseSourceName() const { return pose_source_name_; }

 private:
  RobotLoop(RobotLoopParts parts, tracking::HeadToRobotMapping mapping,
            robotlink::SafetyLimiter limiter, robotlink::RobotLink& link,
            core::PoseHistory& head_history, core::LatestValue<core::Pose>& recentres,
            core::TelemetryStream* head_pose_csv, core::TelemetryStream* robot_target_csv);
  void run();
  void handle(OperatorCommand c, core::TimestampNs now_ns);

  RobotLoopParts parts_;
  std::string pose_source_name_;
  tracking::HeadToRobotMapping mapping_;
  tracking::HeadToRobotMapping initial_mapping_;
  robotlink::SafetyLimiter limiter_;
  tracking::PosePredictor predictor_;
  robotlink::RobotLink& link_;
  core::PoseHistory& head_history_;
  core::LatestValue<core::Pose>& recentres_;
  core::TelemetryStream* head_pose_csv_;
  core::TelemetryStream* robot_target_csv_;
  core::BoundedQueue<OperatorCommand> commands_{64};
  core::LatestValue<RobotLoopStatus> status_;

  // Loop thread state.
  RobotLoopStatus st_;
  bool recentre_pending_ = true;
  bool hold_sent_ = false;
  std::optional<core::Pose> last_head_;
  std::int64_t seq_ = 0;

  std::mutex link_mutex_;  // orders sendTarget() against emergencyStop()'s hold()
  std::atomic<bool> estop_latched_{false};
  std::atomic<std::uint64_t> estop_count_{0};
  std::atomic<core::TimestampNs> estop_ns_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace periscope::app::run
