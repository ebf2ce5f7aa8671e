// teleop/src/robot_loop.cpp — the pose -> robot pipeline thread.
#include "teleop/robot_loop.h"

#include <spdlog/spdlog.h>

#include "robotlink/telemetry_records.h"

namespace periscope::teleop {

core::Result<std::unique_ptr<RobotLoop>> RobotLoop::create(
    RobotLoopParts parts, robotlink::RobotLink& link, HeadTracker& head,
    core::TelemetryStream* head_pose_csv, core::TelemetryStream* robot_target_csv) {
  if (!parts.source) return core::Error{"robot loop: no pose source"};
  auto limiter =
      robotlink::SafetyLimiter::create(parts.safety, head.T_flange_camera(), head.homeJoints());
  if (!limiter) return limiter.error();
  return std::unique_ptr<RobotLoop>(new RobotLoop(std::move(parts), std::move(*limiter), link, head,
                                                  head_pose_csv, robot_target_csv));
}

core::Result<std::unique_ptr<RobotLoop>> RobotLoop::start(RobotLoopParts parts,
                                                          robotlink::RobotLink& link,
                                                          HeadTracker& head,
                                                          core::TelemetryStream* head_pose_csv,
                                                          core::TelemetryStream* robot_target_csv) {
  auto loop = create(std::move(parts), link, head, head_pose_csv, robot_target_csv);
  if (!loop) return loop;
  RobotLoop* l = loop->get();
  l->thread_ = std::thread([l] { l->run(); });
  return loop;
}

RobotLoop::RobotLoop(RobotLoopParts parts, robotlink::SafetyLimiter limiter,
                     robotlink::RobotLink& link, HeadTracker& head,
                     core::TelemetryStream* head_pose_csv, core::TelemetryStream* robot_target_csv)
    : parts_(std::move(parts)),
      pose_source_name_(parts_.source->describe()),
      limiter_(std::move(limiter)),
      link_(link),
      head_(head),
      head_pose_csv_(head_pose_csv),
      robot_target_csv_(robot_target_csv) {
  st_.horizon_ms = parts_.prediction_enabled ? parts_.horizon_ms : 0.0;
  st_.camera_target = core::Pose::fromTransform(head_.T_base_camera_home());
}

RobotLoop::~RobotLoop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(link_mutex_);
  link_.hold();
  spdlog::info("robot loop stopped: robot commanded to hold");
}

void RobotLoop::emergencyStop(core::TimestampNs event_ns) {
  {
    std::lock_guard lock(link_mutex_);
    estop_latched_.store(true);
    link_.hold();  // first, before any bookkeeping
  }
  estop_ns_.store(event_ns);
  estop_count_.fetch_add(1);
  // The log line and the status follow on the loop thread; the stop itself is already done
  // (and latched: a full queue loses only the log line).
  (void)commands_.tryPush(OperatorCommand::kEmergencyStop);
}

void RobotLoop::command(OperatorCommand c) {
  if (c == OperatorCommand::kEmergencyStop) {
    emergencyStop(core::Clock::nowNs());
    return;
  }
  if (!commands_.tryPush(c)) spdlog::warn("robot loop: operator command queue full, command lost");
}

bool RobotLoop::takeStatus(RobotLoopStatus& out) {
  return status_.take(out);
}

void RobotLoop::handle(OperatorCommand c, core::TimestampNs now_ns) {
  switch (c) {
    case OperatorCommand::kToggleEngage:
      handle(st_.engaged ? OperatorCommand::kDisengage : OperatorCommand::kEngage, now_ns);
      return;
    case OperatorCommand::kEngage:
      if (st_.emergency_stop || estop_latched_.load()) {
        spdlog::warn("engage refused: emergency stop is latched (release it first)");
        return;
      }
      if (!st_.engaged) {
        st_.engaged = true;
        recentre_pending_ = true;  // the head's pose now maps to the home camera pose
        spdlog::info("arm engaged");
      }
      return;
    case OperatorCommand::kDisengage:
      if (st_.engaged) {
        st_.engaged = false;
        {
          std::lock_guard lock(link_mutex_);
          link_.hold();
        }
        hold_sent_ = true;
        spdlog::info("arm disengaged: robot holds");
      }
      return;
    case OperatorCommand::kEmergencyStop:
      // Bookkeeping only: emergencyStop() has commanded the hold already.
      hold_sent_ = true;
      if (!st_.emergency_stop)
        spdlog::error("EMERGENCY STOP: streaming stopped, robot commanded to hold");
      st_.emergency_stop = true;
      st_.engaged = false;
      return;
    case OperatorCommand::kReleaseStop:
      if (estop_latched_.load()) {
        {
          std::lock_guard lock(link_mutex_);
          estop_latched_.store(false);
        }
        st_.emergency_stop = false;
        spdlog::warn("emergency stop released (arm stays disengaged until engaged)");
      }
      return;
    case OperatorCommand::kRecentre:
      recentre_pending_ = true;
      return;
    case OperatorCommand::kHorizonUp:
      st_.horizon_ms = std::min(100.0, st_.horizon_ms + 10.0);
      return;
    case OperatorCommand::kHorizonDown:
      st_.horizon_ms = std::max(0.0, st_.horizon_ms - 10.0);
      return;
  }
}

void RobotLoop::read(core::TimestampNs now_ns) {
  OperatorCommand c;
  while (commands_.tryPop(c)) handle(c, now_ns);
  if (estop_latched_.load() && !st_.emergency_stop) handle(OperatorCommand::kEmergencyStop, now_ns);
  st_.estop_count = estop_count_.load();
  st_.estop_ns = estop_ns_.load();

  fresh_head_ = false;
  if (auto head = parts_.source->latest(); head && head_.addSample(*head)) {
    fresh_head_ = true;
    ++st_.head_samples;
    st_.last_head_ns = head->time_ns;
  }
}

void RobotLoop::update(core::TimestampNs now_ns) {
  if (recentre_pending_ && head_.recentre()) recentre_pending_ = false;
  step_.reset();
  if (!st_.engaged || st_.emergency_stop) {
    st_.hold = true;
    st_.hold_reason = robotlink::HoldReason::kNone;
    return;
  }
  // The target for the head a horizon past its newest sample (the sample itself at 0).
  const std::optional<core::Pose>& newest = head_.newest();
  std::optional<core::Pose> desired;
  if (newest) desired = head_.cameraTargetAt(newest->time_ns + core::msToNs(st_.horizon_ms));
  step_ = limiter_.step(desired, newest ? newest->time_ns : 0, now_ns);
  st_.hold = step_->hold;
  st_.hold_reason = step_->reason;
  st_.condition_number = step_->condition_number;
  st_.camera_target = step_->camera;
}

void RobotLoop::write() {
  if (fresh_head_ && head_pose_csv_)
    head_pose_csv_->pushRecord(robotlink::HeadPoseRecord{*head_.newest()});
  if (step_) {
    if (robot_target_csv_)
      robot_target_csv_->pushRecord(robotlink::RobotTargetRecord{seq_, *step_});
    ++seq_;
    if (!step_->hold) sendTarget(*step_);
  } else {
    holdOnce();
  }
  status_.publish(st_);
}

void RobotLoop::sendTarget(const robotlink::LimitedTarget& t) {
  const Eigen::Isometry3d T_base_flange = t.camera.transform() * head_.T_flange_camera().inverse();
  const core::Pose flange = core::Pose::fromTransform(T_base_flange, t.camera.time_ns);
  std::lock_guard lock(link_mutex_);
  if (estop_latched_.load()) {
    // Stopped between update() and now, from another thread: send nothing.
  } else if (link_.sendTarget(flange).ok()) {
    ++st_.targets_sent;
    hold_sent_ = false;
  } else {
    ++st_.targets_refused;
  }
}

void RobotLoop::holdOnce() {
  if (hold_sent_) return;
  std::lock_guard lock(link_mutex_);
  link_.hold();
  hold_sent_ = true;
}

void RobotLoop::run() {
  const core::DurationNs period_ns =
      static_cast<core::DurationNs>(1e9 / std::max(1.0, parts_.loop_rate_hz));
  core::TimestampNs next_ns = core::Clock::nowNs();
  while (!stop_.load(std::memory_order_relaxed)) {
    const core::TimestampNs now_ns = core::Clock::nowNs();
    read(now_ns);
    update(now_ns);
    write();
    next_ns += period_ns;
    if (next_ns < now_ns - 10 * period_ns) next_ns = now_ns;  // fell far behind: don't burst
    core::Clock::sleepUntilNs(next_ns);
  }
}

}  // namespace periscope::teleop
