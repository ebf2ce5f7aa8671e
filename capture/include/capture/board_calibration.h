// capture/board_calibration.h — chessboard detection and mono / stereo calibration with
// OpenCV, producing the project's own camera model (core/camera_model.h).
//
// Views are checked one by one (board found, not touching the image edge, edges sharp enough)
// and a rejected view says why; calibration then runs on the accepted views. A view that passes
// the checks yet makes OpenCV's initialisation fail (the fisheye model's per-view extrinsic
// guess, from a fixed starting lens, breaks on some off-axis boards) is dropped, named by its
// index with OpenCV's complaint, and the calibration runs again without it. Board points are
// in millimetres, so the stereo translation comes out in millimetres.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::capture {

struct BoardSpec {
  int inner_columns = 9;  // inner corners along a row
  int inner_rows = 6;
  double square_mm = 25;
};

struct ViewCheckLimits {
  double max_edge_rise_px = 4.0;  // cv::estimateChessboardSharpness; larger is blurrier
  int edge_margin_px = 4;         // a corner this close to the border means a partial view
};

// One eye's detected board: the inner corners, row by row, in pixels.
struct BoardView {
  std::vector<Eigen::Vector2f> corners_px;
  double edge_rise_px = 0;  // measured sharpness
};

// `gray` is an 8-bit single-channel image, row-major with `stride_bytes`. The error is the
// rejection reason: "board not found (partial, occluded or too oblique)", "blurry (...)", ...
core::Result<BoardView> detectBoard(const std::uint8_t* gray, int width_px, int height_px,
                                    std::size_t stride_bytes, const BoardSpec& board,
                                    const ViewCheckLimits& limits = {});

// The same for one eye (0 left, 1 right) of a side-by-side frame in any pixel format.
core::Result<BoardView> detectBoardInEye(const core::StereoFrame& frame, int eye,
                                         const BoardSpec& board,
                                         const ViewCheckLimits& limits = {});

// A view left out of a calibration.
struct DroppedView {
  std::size_t index = 0;  // into the views passed in
  std::string reason;     // "left eye: fisheye initialisation fails on this view (OpenCV: ...)"
};

struct EyeCalibrationResult {
  core::CameraIntrinsics intrinsics;
  double rms_px = 0;
  std::vector<DroppedView> dropped;  // in the order they were dropped
};

// At least 4 views (after any are dropped). `model` kFisheye (4 coefficients) or
// kRadialTangential (k1 k2 p1 p2 k3). A failure no single view explains is an error carrying
// OpenCV's message.
core::Result<EyeCalibrationResult> calibrateEye(const std::vector<BoardView>& views,
                                                const BoardSpec& board, int width_px, int height_px,
                                                core::DistortionModel model);

struct StereoCalibrationResult {
  core::StereoCalibration calibration;  // rms_px stereo; left_rms_px / right_rms_px per eye
  std::vector<DroppedView> dropped;     // pairs left out (a view bad in one eye drops the pair)
};

// Views taken at the same instants (left[i] and right[i] see the same board pose). Calibrates
// each eye, then the pair with intrinsics fixed, then rectifies.
core::Result<StereoCalibrationResult> calibrateStereo(const std::vector<BoardView>& left,
                                                      const std::vector<BoardView>& right,
                                                      const BoardSpec& board, int eye_width_px,
                                                      int eye_height_px,
                                                      core::DistortionModel model);

}  // namespace periscope::capture
