// capture/src/board_calibration.cpp — chessboard checks and OpenCV calibration calls.
#include "capture/board_calibration.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "mat_frame.h"

namespace periscope::capture {
namespace {

std::vector<cv::Point3f> boardPoints(const BoardSpec& b) {
  std::vector<cv::Point3f> pts;
  for (int r = 0; r < b.inner_rows; ++r)
    for (int c = 0; c < b.inner_columns; ++c)
      pts.emplace_back(static_cast<float>(c * b.square_mm), static_cast<float>(r * b.square_mm),
                       0.f);
  return pts;
}

std::vector<cv::Point2f> toCv(const BoardView& v) {
  std::vector<cv::Point2f> out;
  out.reserve(v.corners_px.size());
  for (const auto& p : v.corners_px) out.emplace_back(p.x(), p.y());
  return out;
}

core::CameraIntrinsics fromCv(const cv::Mat& K, const cv::Mat& D, int w, int h,
                              core::DistortionModel model) {
  core::CameraIntrinsics k;
  k.width_px = w;
  k.height_px = h;
  k.model = model;
  k.fx_px = K.at<double>(0, 0);
  k.fy_px = K.at<double>(1, 1);
  k.cx_px = K.at<double>(0, 2);
  k.cy_px = K.at<double>(1, 2);
  k.distortion = {};
  for (int i = 0; i < std::min<int>(8, static_cast<int>(D.total())); ++i)
    k.distortion[static_cast<std::size_t>(i)] = D.at<double>(i);
  return k;
}

Eigen::Matrix3d toEigen(const cv::Mat& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  return out;
}

const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-10);
// The stereo step only solves the 6-dof relative pose (intrinsics fixed); OpenCV's fisheye
// stereo solver is slow per iteration, and converges well before this.
const cv::TermCriteria kStereoCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-8);

}  // namespace

core::Result<BoardView> detectBoard(const std::uint8_t* gray, int width_px, int height_px,
                                    std::size_t stride_bytes, const BoardSpec& board,
                                    const ViewCheckLimits& limits) {
  const cv::Mat image(height_px, width_px, CV_8UC1, const_cast<std::uint8_t*>(gray), stride_bytes);
  const cv::Size pattern(board.inner_columns, board.inner_rows);
  std::vector<cv::Point2f> corners;
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (!cv::findChessboardCorners(image, pattern, corners, flags))
    return core::Error{"board not found (partial, occluded or too oblique)"};
  for (const auto& p : corners) {
    if (p.x < limits.edge_margin_px || p.y < limits.edge_margin_px ||
        p.x > width_px - 1 - limits.edge_margin_px || p.y > height_px - 1 - limits.edge_margin_px)
      return core::Error{"board touches the image edge (partial view)"};
  }
  cv::cornerSubPix(image, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 60, 1e-4));
  const cv::Scalar sharp = cv::estimateChessboardSharpness(image, pattern, corners);
  if (sharp[0] > limits.max_edge_rise_px) {
    std::ostringstream s;
    s.precision(2);
    s << std::fixed << "blurry (edge rise " << sharp[0] << " px > " << limits.max_edge_rise_px
      << " px)";
    return core::Error{s.str()};
  }
  BoardView v;
  v.edge_rise_px = sharp[0];
  for (const auto& p : corners) v.corners_px.emplace_back(p.x, p.y);
  return v;
}

core::Result<BoardView> detectBoardInEye(const core::StereoFrame& frame, int eye,
                                         const BoardSpec& board, const ViewCheckLimits& limits) {
  cv::Mat bgr, gray;
  detail::frameToBgr(frame, bgr);
  const int w = frame.eyeWidthPx();
  cv::cvtColor(bgr(cv::Rect(eye * w, 0, w, frame.height_px)), gray, cv::COLOR_BGR2GRAY);
  return detectBoard(gray.data, gray.cols, gray.rows, gray.step, board, limits);
}

core::Result<EyeCalibrationResult> calibrateEye(const std::vector<BoardView>& views,
                                                const BoardSpec& board, int width_px, int height_px,
                                                core::DistortionModel model) {
  if (views.size() < 4)
    return core::Error{"calibration needs at least 4 accepted views, got " +
                       std::to_string(views.size())};
  const auto pts = boardPoints(board);
  std::vector<std::vector<cv::Point3f>> object(views.size(), pts);
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) image.push_back(toCv(v));
  const cv::Size size(width_px, height_px);
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  EyeCalibrationResult out;
  try {
    if (model == core::DistortionModel::kFisheye) {
      out.rms_px = cv::fisheye::calibrate(
          object, image, size, K, D, rvecs, tvecs,
          cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW, kCriteria);
    } else if (model == core::DistortionModel::kRadialTangential) {
      out.rms_px = cv::calibrateCamera(object, image, size, K, D, rvecs, tvecs, 0, kCriteria);
    } else {
      return core::Error{"calibration: choose the fisheye or radial-tangential model"};
    }
  } catch (const cv::Exception& e) {
    return core::Error{"calibration failed (views too similar or too few corners?): " + e.msg};
  }
  out.intrinsics = fromCv(K, D, width_px, height_px, model);
  return out;
}

core::Result<core::StereoCalibration> calibrateStereo(const std::vector<BoardView>& left,
                                                      const std::vector<BoardView>& right,
                                                      const BoardSpec& board, int w, int h,
                                                      core::DistortionModel model) {
  if (left.size() != right.size())
    return core::Error{"stereo calibration needs the same number of left and right views"};
  auto l = calibrateEye(left, board, w, h, model);
  if (!l) return core::Error{"left eye: " + l.error().message};
  auto r = calibrateEye(right, board, w, h, model);
  if (!r) return core::Error{"right eye: " + r.error().message};
  const auto toK = [](const core::CameraIntrinsics& k) {
    return cv::Mat((cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1));
  };
  const auto toD = [&](const core::CameraIntrinsics& k) {
    const int n = model == core::DistortionModel::kFisheye ? 4 : 5;
    cv::Mat D(1, n, CV_64F);
    for (int i = 0; i < n; ++i) D.at<double>(i) = k.distortion[static_cast<std::size_t>(i)];
    return D;
  };
  cv::Mat K1 = toK(l->intrinsics), D1 = toD(l->intrinsics), K2 = toK(r->intrinsics),
          D2 = toD(r->intrinsics);
  const auto pts = boardPoints(board);
  std::vector<std::vector<cv::Point3f>> object(left.size(), pts);
  std::vector<std::vector<cv::Point2f>> il, ir;
  for (std::size_t i = 0; i < left.size(); ++i) {
    il.push_back(toCv(left[i]));
    ir.push_back(toCv(right[i]));
  }
  const cv::Size size(w, h);
  cv::Mat R, T, R1, R2, P1, P2, Q, E, F;
  core::StereoCalibration c;
  try {
    if (model == core::DistortionModel::kFisheye) {
      c.rms_px = cv::fisheye::stereoCalibrate(object, il, ir, K1, D1, K2, D2, size, R, T,
                                              cv::fisheye::CALIB_FIX_INTRINSIC, kStereoCriteria);
      cv::fisheye::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q,
                                 cv::CALIB_ZERO_DISPARITY, size);
    } else {
      c.rms_px = cv::stereoCalibrate(object, il, ir, K1, D1, K2, D2, size, R, T, E, F,
                                     cv::CALIB_FIX_INTRINSIC, kStereoCriteria);
      cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY);
    }
  } catch (const cv::Exception& e) {
    return core::Error{"stereo calibration failed: " + e.msg};
  }
  T.convertTo(T, CV_64F);
  c.left = {l->intrinsics, toEigen(R1)};
  c.right = {r->intrinsics, toEigen(R2)};
  c.right_from_left_mm = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  c.origin = "periscope calibrate";
  return c;
}

}  // namespace periscope::capture
