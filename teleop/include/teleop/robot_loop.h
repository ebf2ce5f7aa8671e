// teleop/robot_loop.h — the pose thread: head pose -> head tracker (predictor, mapping) ->
// safety limiter -> controller link, at the loop's rate (500 Hz by default).
//
// Lifecycle: create() builds a loop that does not run; start() builds one and starts its thread,
// which ticks until the destructor, which joins it and tells the link to hold. Each tick is three
// phases, in order (in the manner of a ros2_control read(); update(); write()):
//   read(now)   operator commands, the stop latch, the newest head sample into the tracker;
//   update(now) recentre, predict, map, limit: the step to write (or none: the arm holds);
//   write()     the target or the hold to the link, the head and target telemetry, the status.
// The phases are public so a test can drive a loop made by create() one phase at a time; on a
// started loop only its own thread calls them.
//
// Threads: the loop's thread owns the pose source and the limiter, and is the head tracker's
// one writer (teleop/head_tracker.h: every head sample and every recentre go through it, and the
// display reads the same tracker). command() and emergencyStop() may be called from any thread;
// takeStatus() from one consumer thread (the render loop's HUD).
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
#include "core/telemetry.h"
#include "robotlink/robot_link.h"
#include "robotlink/safety_limiter.h"
#include "teleop/head_tracker.h"
#include "teleop/operator_command.h"
#include "tracking/pose_source.h"

namespace periscope::teleop {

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
  robotlink::SafetyConfig safety;
  bool prediction_enabled = true;  // off: the horizon starts at 0 (the operator may raise it)
  double horizon_ms = 0;           // how far ahead the target is predicted
  double loop_rate_hz = 500;
};

class RobotLoop {
 public:
  // `link`, `head` and the telemetry streams (nullable) must outlive the loop. Errors: invalid
  // safety configuration. create(): not running (a test ticks it); start(): running.
  static core::Result<std::unique_ptr<RobotLoop>> create(RobotLoopParts parts,
                                                         robotlink::RobotLink& link,
                                                         HeadTracker& head,
                                                         core::TelemetryStream* head_pose_csv,
                                                         core::TelemetryStream* robot_target_csv);
  static core::Result<std::unique_ptr<RobotLoop>> start(RobotLoopParts parts,
                                                        robotlink::RobotLink& link,
                                                        HeadTracker& head,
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
  // The pose source's description ("openhmd: Rift (DK2)"); fixed at start, any thread.
  const std::string& poseSourceName() const { return pose_source_name_; }

  // The phases of one tick (see the top of this file); the loop's thread only.
  void read(core::TimestampNs now_ns);
  void update(core::TimestampNs now_ns);
  void write();
  // What update() decided, for write(): the limited step, or none (disengaged: hold).
  const std::optional<robotlink::LimitedTarget>& step() const { return step_; }
  const RobotLoopStatus& status() const { return st_; }  // the loop's thread only

 private:
  RobotLoop(RobotLoopParts parts, robotlink::SafetyLimiter limiter, robotlink::RobotLink& link,
            HeadTracker& head, core::TelemetryStream* head_pose_csv,
            core::TelemetryStream* robot_target_csv);
  void run();
  void handle(OperatorCommand c, core::TimestampNs now_ns);
  void sendTarget(const robotlink::LimitedTarget& t);
  void holdOnce();

  RobotLoopParts parts_;
  std::string pose_source_name_;
  robotlink::SafetyLimiter limiter_;
  robotlink::RobotLink& link_;
  HeadTracker& head_;
  core::TelemetryStream* head_pose_csv_;
  core::TelemetryStream* robot_target_csv_;
  core::BoundedQueue<OperatorCommand> commands_{64};
  core::LatestValue<RobotLoopStatus> status_;

  // Loop thread state.
  RobotLoopStatus st_;
  bool recentre_pending_ = true;
  bool hold_sent_ = false;
  bool fresh_head_ = false;  // read() took a new head sample
  std::optional<robotlink::LimitedTarget> step_;
  std::int64_t seq_ = 0;

  std::mutex link_mutex_;  // orders sendTarget() against emergencyStop()'s hold()
  std::atomic<bool> estop_latched_{false};
  std::atomic<std::uint64_t> estop_count_{0};
  std::atomic<core::TimestampNs> estop_ns_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace periscope::teleop
