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
//
// Enable (RobotLoopParts::enable, teleop/enable_config.h): with kToggle, kEngage/kToggleEngage
// engage as above. With kHoldToRun the arm follows only while an enable input is held
// (setEnable(), any thread): a press engages, and the release of the last held input commands
// the hold through the link on the releasing thread before setEnable() returns, under the same
// mutex as emergencyStop(), so no target reaches the link after it; kEngage is refused.
// Video (RobotLoopParts::hold_on_video_stall_ms > 0): the display reports the capture time of
// each camera frame it shows (videoFrameShown(), one atomic store). While engaged, a newest
// shown frame older than the limit holds the arm and disengages it (hold reason video stall);
// it does not re-engage by itself. Before the display has shown any frame, an engaged arm holds
// (video stall) without disengaging, so an engage at start waits for the first frame. A frozen
// render thread stops reporting, so it counts as a stall too.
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
#include "teleop/enable_config.h"
#include "teleop/enable_input.h"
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
  EnableMode enable_mode = EnableMode::kToggle;
  bool enable_held = false;  // hold-to-run: an enable input is held now
  // Why the loop itself last disengaged the arm (kVideoStall, kEnableReleased); kNone once
  // engaged again, or when the operator disengaged.
  robotlink::HoldReason disengaged_by = robotlink::HoldReason::kNone;
  double video_age_ms = -1;           // newest shown camera frame's age; -1: none yet, or no check
  std::uint64_t video_stalls = 0;     // times a video stall disengaged the arm
  std::uint64_t enable_releases = 0;  // hold-to-run: releases that disengaged the arm
};

struct RobotLoopParts {
  std::unique_ptr<tracking::PoseSource> source;
  robotlink::SafetyConfig safety;
  bool prediction_enabled = true;  // off: the horizon starts at 0 (the operator may raise it)
  double horizon_ms = 0;           // how far ahead the target is predicted
  double loop_rate_hz = 500;
  EnableMode enable = EnableMode::kToggle;
  double hold_on_video_stall_ms = 0;  // 0: no video check (a loop with no display)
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
  // Any thread. An enable input pressed or released (hold-to-run; ignored with toggle). The
  // release of the last held input commands the hold through the link before it returns.
  void setEnable(EnableSource source, bool held, core::TimestampNs event_ns);
  // Any thread (the render loop): the capture time, on core::Clock, of the camera frame the
  // display now shows. Lock-free: one atomic store.
  void videoFrameShown(core::TimestampNs capture_ns) {
    video_capture_ns_.store(capture_ns, std::memory_order_release);
  }
  bool takeStatus(RobotLoopStatus& out);  // one consumer thread
  // The pose source's description ("openhmd: Rift (DK2)"); fixed at start, any thread.
  const std::string& poseSourceName() const { return pose_source_name_; }
  EnableMode enableMode() const { return parts_.enable; }  // fixed at start, any thread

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
  void engage();
  void disengage(robotlink::HoldReason by);  // the hold to the link, once
  void readEnable();
  bool videoLost(core::TimestampNs now_ns);  // engaged only: a stall disengages
  robotlink::LimitedTarget loopHold(robotlink::HoldReason reason, core::TimestampNs now_ns) const;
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
  std::uint64_t enable_presses_seen_ = 0;
  // A disengage by the loop writes one hold row (its reason) on the next update().
  robotlink::HoldReason hold_row_ = robotlink::HoldReason::kNone;

  std::mutex link_mutex_;  // orders sendTarget() against emergencyStop()'s hold()
  std::atomic<bool> estop_latched_{false};
  std::atomic<std::uint64_t> estop_count_{0};
  std::atomic<core::TimestampNs> estop_ns_{0};
  std::atomic<unsigned> enable_held_{0};  // one bit per EnableSource; written under link_mutex_
  std::atomic<std::uint64_t> enable_presses_{0};  // none held -> one held
  std::atomic<core::TimestampNs> video_capture_ns_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace periscope::teleop
