// teleop/frame_record.h — frames.csv: one row per displayed frame (docs/telemetry.md).
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "core/frames_csv.h"
#include "core/pose.h"
#include "core/pose_history.h"
#include "core/stereo_frame.h"
#include "core/telemetry.h"

namespace periscope::teleop {

struct FrameRecord {
  static constexpr auto kColumns = core::kFramesCsvColumns;  // the row() order below
  std::int64_t display_index = 0;
  core::TimestampNs pose_sample_ns = 0;        // newest head sample behind the view
  core::TimestampNs predicted_display_ns = 0;  // when this frame's photons are expected
  std::int64_t camera_seq_index = -1;          // -1: no camera frame yet
  core::TimestampNs capture_ns = 0;
  core::TimestampNs robot_pose_ns = 0;  // camera pose used for reprojection (its time)
  Eigen::Quaterniond view = Eigen::Quaterniond::Identity();  // shown view, base frame
  double upload_ms = 0, draw_ms = 0, gpu_ms = -1;
  core::TimestampNs swap_ns = 0;
  bool missed_vsync = false;
  core::TimestampNs publish_ns = 0;  // when the frame entered the mailbox
  bool reprojection = false;
  double correction_deg = 0;  // angle of the reprojection rotation
  bool hold = true;           // the arm was holding

  std::array<core::TelemetryValue, 19> row() const {
    return {display_index,
            pose_sample_ns,
            predicted_display_ns,
            camera_seq_index,
            capture_ns,
            robot_pose_ns,
            view.w(),
            view.x(),
            view.y(),
            view.z(),
            upload_ms,
            draw_ms,
            gpu_ms,
            swap_ns,
            missed_vsync,
            publish_ns,
            reprojection,
            correction_deg,
            hold};
  }
};

// Fills the shown camera frame's fields of `rec` (both display paths: window/headless and
// OpenXR) and returns the camera's pose at the frame's capture time from the arm's feedback, or
// none when the history has no sample within 200 ms of it (no reprojection then).
inline std::optional<core::Pose> recordShownFrame(FrameRecord& rec, const core::StereoFrame& frame,
                                                  const core::PoseHistory& camera_history) {
  rec.camera_seq_index = frame.sequence;
  rec.capture_ns = frame.capture_ns;
  rec.publish_ns = frame.publish_ns;
  auto captured = camera_history.at(frame.capture_ns, 200 * core::kNsPerMs);
  if (captured) {
    rec.robot_pose_ns = captured->time_ns;
    rec.view = captured->orientation;
  }
  return captured;
}

}  // namespace periscope::teleop
