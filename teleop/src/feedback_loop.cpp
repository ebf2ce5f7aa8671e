// teleop/src/feedback_loop.cpp — flange feedback -> camera pose history + robot_state.csv.
#include "teleop/feedback_loop.h"

#include <utility>

#include "robotlink/robot_telemetry.h"

namespace periscope::teleop {

FeedbackLoop::FeedbackLoop(robotlink::RobotLink& link, const Eigen::Isometry3d& T_flange_camera,
                           core::PoseHistory& camera_history,
                           core::TelemetryStream* robot_state_csv)
    : FeedbackLoop(
          [&link](core::Pose& flange, std::array<double, 6>& joints) {
            return link.pollFeedback(flange, joints);
          },
          T_flange_camera, camera_history, robot_state_csv) {}

FeedbackLoop::FeedbackLoop(PollFeedback poll, const Eigen::Isometry3d& T_flange_camera,
                           core::PoseHistory& camera_history,
                           core::TelemetryStream* robot_state_csv)
    : poll_(std::move(poll)),
      T_flange_camera_(T_flange_camera),
      camera_history_(camera_history),
      robot_state_csv_(robot_state_csv) {
  thread_ = std::thread([this] { run(); });
}

FeedbackLoop::~FeedbackLoop() {
  stop_.store(true);
  thread_.join();
}

void FeedbackLoop::run() {
  core::Pose flange;
  std::array<double, 6> joints{};
  while (!stop_.load(std::memory_order_relaxed)) {
    while (poll_(flange, joints)) {
      const core::Pose camera =
          core::Pose::fromTransform(flange.transform() * T_flange_camera_, flange.time_ns);
      camera_history_.push(camera);
      samples_.fetch_add(1, std::memory_order_relaxed);
      if (robot_state_csv_) {
        robotlink::RobotStateRecord r;
        r.time_ns = camera.time_ns;
        r.position_mm = {camera.position_mm.x(), camera.position_mm.y(), camera.position_mm.z()};
        r.quaternion_wxyz = {camera.orientation.w(), camera.orientation.x(), camera.orientation.y(),
                             camera.orientation.z()};
        for (int i = 0; i < 6; ++i) r.joints_deg[i] = core::radToDeg(joints[i]);
        robot_state_csv_->pushRecord(r);
      }
    }
    core::Clock::sleepUntilNs(core::Clock::nowNs() + core::kNsPerMs);
  }
}

}  // namespace periscope::teleop
