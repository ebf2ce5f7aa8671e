// teleop/view_solver.h — what a displayed frame shows (the display loop's view): which camera
// frame, which head pose, and the reprojection rotation ΔR between the camera's pose at capture
// and the pose the head asks for at display time.
//
// The head and the camera target it asks for come from the run's one head tracker (its display
// reader, teleop/head_tracker.h), so both threads predict and map the head identically.
// Render thread only (the GL thread: it uploads to the display target's FrameDrawer).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "core/frame_mailbox.h"
#include "core/pose.h"
#include "core/pose_history.h"
#include "core/result.h"
#include "core/stereo_frame.h"
#include "renderer/frame_drawer.h"
#include "teleop/frame_record.h"
#include "teleop/head_tracker.h"
#include "teleop/robot_loop.h"

namespace periscope::teleop {

class ViewSolver {
 public:
  // Everything outlives the solver. `prediction` (run.prediction): predict the head to each
  // frame's display time, else show the newest sample as it is.
  ViewSolver(HeadTracker& head, core::FrameMailbox& mailbox, RobotLoop& robot_loop,
             const core::PoseHistory& camera_history, bool prediction);

  // Once per frame: the head tracker's newest state (head sample, predictor, recentre).
  void takeHeadUpdates();
  // The newest camera frame from the mailbox; uploaded to `drawer` when `can_upload` (OpenXR:
  // once the eye views are known), also again after the drawer's GPU pass was remade. Errors
  // making the GPU pass end the loop; a failed upload is logged once and the frame not shown.
  core::Status takeFrame(renderer::FrameDrawer& drawer, bool can_upload = true);

  // The reprojection for a frame shown at `display_ns`: the head the target tracks itself when
  // it is the pose source (`target_head`, OpenXR, located at `located_ns`; the runtime predicts
  // to its own display), else the newest head sample predicted to `display_ns` (run.prediction).
  Eigen::Matrix3d view(FrameRecord& rec, core::TimestampNs display_ns,
                       const std::optional<core::Pose>& target_head, core::TimestampNs located_ns,
                       bool reprojection);

  bool haveFrame() const { return have_frame_; }             // a frame is on the GPU
  const core::StereoFrame& frame() const { return frame_; }  // the one on the GPU
  std::uint64_t framesShown() const { return frames_shown_; }
  const std::optional<core::Pose>& newestHead() const { return head_.newest(); }
  // Displayed camera frames with reprojection on, and those among them with no camera pose at
  // capture (no arm feedback near the capture time): those are shown as the camera saw them.
  std::uint64_t reprojectedFrames() const { return reprojected_frames_; }
  std::uint64_t framesWithoutCapturePose() const { return frames_without_capture_pose_; }
  bool capturePoseMissing() const { return capture_pose_missing_; }  // the newest such frame

 private:
  std::optional<core::Pose> predictedHead(core::TimestampNs display_ns) const;
  // Fills the shown frame's fields of `rec`; identity without a head, a centred mapping or the
  // camera's pose at capture.
  Eigen::Matrix3d reproject(FrameRecord& rec, const std::optional<core::Pose>& head,
                            bool reprojection);

  HeadTracker::Display& head_;
  core::FrameMailbox& mailbox_;
  RobotLoop& robot_loop_;
  const core::PoseHistory& camera_history_;
  bool prediction_;
  core::StereoFrame frame_;     // on the GPU
  core::StereoFrame incoming_;  // taken from the mailbox, not yet uploaded
  bool have_frame_ = false;
  bool frame_pending_ = false;  // taken from the mailbox, not yet uploaded
  std::uint64_t frames_shown_ = 0;
  std::uint64_t reprojected_frames_ = 0;
  std::uint64_t frames_without_capture_pose_ = 0;
  bool capture_pose_missing_ = false;
  std::string upload_error_;
};

// The reprojection rotation in the camera's optical frame (x right, y down, z forward):
// ray_captured = delta_R * ray_desired, from the camera tool orientations (docs/frames.md axes)
// the head asks for now and the camera had at capture.
Eigen::Matrix3d reprojectionRotation(const Eigen::Quaterniond& R_base_camera_desired,
                                     const Eigen::Quaterniond& R_base_camera_captured);

}  // namespace periscope::teleop
