// teleop/feedback_loop.h — robot feedback thread: the arm's measured flange pose becomes the
// camera pose history (for reprojection and the virtual camera) and robot_state.csv rows.
//
// Thread: its own, polling its source every millisecond (a source never blocks). Ownership: the
// source (a link, or whatever the poll function reads), the history and the stream (nullable)
// must outlive the loop; the destructor joins the thread before any of them may go, so declare
// the loop after what it touches.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <thread>

#include "core/pose_history.h"
#include "core/telemetry.h"
#include "robotlink/robot_link.h"

namespace periscope::teleop {

class FeedbackLoop {
 public:
  // The newest flange pose and joints since the last call; false when none is new. Called on
  // the loop's thread only.
  using PollFeedback = std::function<bool(core::Pose& flange, std::array<double, 6>& joints)>;

  FeedbackLoop(robotlink::RobotLink& link, const Eigen::Isometry3d& T_flange_camera,
               core::PoseHistory& camera_history, core::TelemetryStream* robot_state_csv);
  FeedbackLoop(PollFeedback poll, const Eigen::Isometry3d& T_flange_camera,
               core::PoseHistory& camera_history, core::TelemetryStream* robot_state_csv);
  ~FeedbackLoop();
  FeedbackLoop(const FeedbackLoop&) = delete;
  FeedbackLoop& operator=(const FeedbackLoop&) = delete;

  std::uint64_t samples() const { return samples_.load(std::memory_order_relaxed); }

 private:
  void run();
  PollFeedback poll_;
  Eigen::Isometry3d T_flange_camera_;
  core::PoseHistory& camera_history_;
  core::TelemetryStream* robot_state_csv_;
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started once everything it touches exists
};

}  // namespace periscope::teleop
