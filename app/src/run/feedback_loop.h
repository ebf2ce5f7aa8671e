// app/src/run/feedback_loop.h — robot feedback thread: the arm's measured flange pose becomes the
// camera pose history (for reprojection and the virtual camera) and robot_state.csv rows.
//
// Thread: its own, polling the link every millisecond (the link never blocks). Ownership: the
// link, the history and the stream (nullable) must outlive the loop.
#pragma once

#include <atomic>
#include <thread>

#include "core/pose_history.h"
#include "core/telemetry.h"
#include "robotlink/robot_link.h"

namespace periscope::app::run {

class FeedbackLoop {
 public:
  FeedbackLoop(robotlink::RobotLink& link, const Eigen::Isometry3d& T_flange_camera,
               core::PoseHistory& camera_history, core::TelemetryStream* robot_state_csv);
  ~FeedbackLoop();
  FeedbackLoop(const FeedbackLoop&) = delete;
  FeedbackLoop& operator=(const FeedbackLoop&) = delete;

  std::uint64_t samples() const { return samples_.load(std::memory_order_relaxed); }

 private:
  void run();
  robotlink::RobotLink& link_;
  Eigen::Isometry3d T_flange_camera_;
  core::PoseHistory& camera_history_;
  core::TelemetryStream* robot_state_csv_;
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace periscope::app::run
