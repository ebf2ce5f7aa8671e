// teleop/src/view_solver.cpp — frame, head and reprojection for each displayed frame.
#include "teleop/view_solver.h"

#include <spdlog/spdlog.h>

#include <utility>

namespace periscope::teleop {

Eigen::Matrix3d reprojectionRotation(const Eigen::Quaterniond& R_base_camera_desired,
                                     const Eigen::Quaterniond& R_base_camera_captured) {
  // Camera tool frame (x right, y up, looks along -z) -> optical frame (x right, y down, z fwd).
  const Eigen::Matrix3d R_camera_opt = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Matrix3d R_base_opt_desired =
      R_base_camera_desired.toRotationMatrix() * R_camera_opt;
  const Eigen::Matrix3d R_base_opt_captured =
      R_base_camera_captured.toRotationMatrix() * R_camera_opt;
  return R_base_opt_captured.transpose() * R_base_opt_desired;
}

ViewSolver::ViewSolver(HeadTracker& head, core::FrameMailbox& mailbox, RobotLoop& robot_loop,
                       const core::PoseHistory& camera_history, bool prediction)
    : head_(head.display()),
      mailbox_(mailbox),
      robot_loop_(robot_loop),
      camera_history_(camera_history),
      prediction_(prediction) {}

void ViewSolver::takeHeadUpdates() {
  head_.refresh();
}

core::Status ViewSolver::takeFrame(renderer::FrameDrawer& drawer, bool can_upload) {
  // A new frame waits in incoming_ until it is on the GPU: frame_ stays the one shown (its
  // capture time and pose are what telemetry and reprojection use) if the upload fails.
  if (mailbox_.takeNewest(incoming_)) frame_pending_ = true;
  if (!can_upload || !(frame_pending_ || (have_frame_ && !drawer.ready()))) return {};
  core::StereoFrame& next = frame_pending_ ? incoming_ : frame_;
  if (auto st = drawer.prepare(next); !st) return st;
  if (auto st = drawer.upload(next); !st) {
    if (upload_error_ != st.error().message) spdlog::error("frame upload: {}", st.error().message);
    upload_error_ = st.error().message;
    frame_pending_ = false;
    return {};
  }
  if (frame_pending_) {
    std::swap(frame_, incoming_);
    ++frames_shown_;
    // The pose loop's video-stall check reads this; a render thread that stops getting here
    // (frozen, or no frames) ages it.
    robot_loop_.videoFrameShown(frame_.capture_ns);
  }
  have_frame_ = true;
  frame_pending_ = false;
  return {};
}

std::optional<core::Pose> ViewSolver::predictedHead(core::TimestampNs display_ns) const {
  return prediction_ ? head_.poseAt(display_ns) : head_.newest();
}

Eigen::Matrix3d ViewSolver::view(FrameRecord& rec, core::TimestampNs display_ns,
                                 const std::optional<core::Pose>& target_head,
                                 core::TimestampNs located_ns, bool reprojection) {
  std::optional<core::Pose> head;
  if (target_head) {
    head = target_head;
    rec.pose_sample_ns = located_ns;  // when the target's tracking was last read
  } else if (head_.newest()) {
    head = predictedHead(display_ns);
    rec.pose_sample_ns = head_.newest()->time_ns;
  }
  if (!have_frame_) return Eigen::Matrix3d::Identity();
  return reproject(rec, head, reprojection);
}

Eigen::Matrix3d ViewSolver::reproject(FrameRecord& rec, const std::optional<core::Pose>& head,
                                      bool reprojection) {
  const auto captured = recordShownFrame(rec, frame_, camera_history_);
  if (reprojection) {
    ++reprojected_frames_;
    capture_pose_missing_ = !captured;
    if (!captured) ++frames_without_capture_pose_;
  }
  const std::optional<core::Pose> desired = head ? head_.mapHead(*head) : std::nullopt;
  if (!reprojection || !captured || !desired) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d delta_R = reprojectionRotation(desired->orientation, captured->orientation);
  rec.view = desired->orientation;
  rec.correction_deg = core::radToDeg(Eigen::AngleAxisd(delta_R).angle());
  return delta_R;
}

}  // namespace periscope::teleop
