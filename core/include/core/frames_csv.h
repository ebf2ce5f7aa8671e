// core/frames_csv.h — the columns of frames.csv (docs/telemetry.md), in one place: the run loop's
// and `periscope render`'s writers take their header from here, analysis's reader its names.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

namespace periscope::core {

// One name per column, in file order; FramesColumn indexes this list.
enum class FramesColumn : std::size_t {
  kDisplayIndex,
  kPoseSampleNs,
  kPredictedDisplayNs,
  kCameraSeqIndex,
  kCaptureNs,
  kRobotPoseNs,
  kViewQw,
  kViewQx,
  kViewQy,
  kViewQz,
  kUploadMs,
  kDrawMs,
  kGpuMs,
  kSwapNs,
  kMissedVsyncFlag,
  kPublishNs,
  kReprojectionFlag,
  kCorrectionDeg,
  kHoldFlag,
  kCount
};

inline constexpr std::array<std::string_view, static_cast<std::size_t>(FramesColumn::kCount)>
    kFramesCsvColumns{"display_index",    "pose_sample_ns",    "predicted_display_ns",
                      "camera_seq_index", "capture_ns",        "robot_pose_ns",
                      "view_qw",          "view_qx",           "view_qy",
                      "view_qz",          "upload_ms",         "draw_ms",
                      "gpu_ms",           "swap_ns",           "missed_vsync_flag",
                      "publish_ns",       "reprojection_flag", "correction_deg",
                      "hold_flag"};

constexpr std::string_view framesColumn(FramesColumn c) {
  return kFramesCsvColumns[static_cast<std::size_t>(c)];
}

}  // namespace periscope::core
