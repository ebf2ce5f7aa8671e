// capture/src/board_calibration.cpp — chessboard checks and OpenCV calibration calls.
#include "capture/board_calibration.h"

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "capture/src/mat_frame.h"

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
// Stops before the first iteration (any change is below epsilon): only the per-view
// initialisation runs. One view alone must not be iterated: its update is underdetermined and
// the next initialisation would fail on good views too.
const cv::TermCriteria kInitialisationOnly(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1,
                                           1e300);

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

namespace {

using Subset = std::vector<std::size_t>;
// One OpenCV step over a subset of the views; throws cv::Exception as OpenCV does.
using Step = std::function<void(const Subset&)>;

// The failures a single view can cause: the fisheye per-view extrinsic guess (InitExtrinsics'
// assertions, CALIB_CHECK_COND) and a stereo pair that disagrees with the rest.
bool isViewFailure(const cv::Exception& e) {
  return e.func.find("InitExtrinsics") != std::string::npos ||
         e.err.find("CALIB_CHECK_COND") != std::string::npos ||
         e.err.find("abs_max < threshold") != std::string::npos;
}

std::string describe(const cv::Exception& e) {
  return e.err + (e.func.empty() ? "" : " in " + e.func);
}

struct Culprit {
  std::size_t position = 0;  // in the active subset
  std::string why;
};

// The views to blame for `e`: the one OpenCV names; else those whose step fails on their own
// (the fisheye initialisation starts every view from the same lens guess, so a view that breaks
// it breaks it alone too); else the one view without which the rest succeed.
std::vector<Culprit> blame(const cv::Exception& e, const Subset& active, const Step& full,
                           const Step& solo) {
  static const std::string kNamed = "input array ";
  if (const auto p = e.err.find(kNamed); p != std::string::npos) {
    const std::size_t k = std::strtoul(e.err.c_str() + p + kNamed.size(), nullptr, 10);
    if (k < active.size()) return {{k, describe(e)}};
  }
  std::vector<Culprit> out;
  for (std::size_t i = 0; i < active.size(); ++i) {
    try {
      solo({active[i]});
    } catch (const cv::Exception& alone) {
      if (isViewFailure(alone)) out.push_back({i, describe(alone)});
    }
  }
  if (!out.empty()) return out;
  for (std::size_t i = 0; i < active.size(); ++i) {
    Subset rest = active;
    rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(i));
    try {
      full(rest);
      return {{i, describe(e)}};
    } catch (const cv::Exception&) {
    }
  }
  return {};
}

// Runs `full` on `active`, dropping the views a failure is blamed on and retrying, until it
// succeeds, fewer than 4 views are left, or a failure no view explains.
core::Status runDroppingViews(Subset& active, const Step& full, const Step& solo,
                              const std::string& stage, std::vector<DroppedView>& dropped) {
  for (;;) {
    if (active.size() < 4)
      return core::Error{stage + " needs at least 4 views, " + std::to_string(active.size()) +
                         " left" +
                         (dropped.empty() ? ""
                                          : " after dropping " + std::to_string(dropped.size()) +
                                                " that broke its initialisation")};
    try {
      full(active);
      return {};
    } catch (const cv::Exception& e) {
      if (!isViewFailure(e)) return core::Error{stage + " failed: " + e.msg};
      auto culprits = blame(e, active, full, solo);
      if (culprits.empty())
        return core::Error{stage + " failed and leaving out any one view does not help: " + e.msg};
      std::sort(culprits.begin(), culprits.end(),
                [](const Culprit& a, const Culprit& b) { return a.position > b.position; });
      for (const auto& c : culprits) {
        dropped.push_back(
            {active[c.position], "initialisation fails on this view (OpenCV: " + c.why + ")"});
        active.erase(active.begin() + static_cast<std::ptrdiff_t>(c.position));
      }
    }
  }
}

template <class T>
std::vector<T> pick(const std::vector<T>& all, const Subset& which) {
  std::vector<T> out;
  out.reserve(which.size());
  for (std::size_t i : which) out.push_back(all[i]);
  return out;
}

Subset allOf(std::size_t n) {
  Subset s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = i;
  return s;
}

core::Result<EyeCalibrationResult> calibrateEyeIn(const std::vector<BoardView>& views,
                                                  const BoardSpec& board, int width_px,
                                                  int height_px, core::DistortionModel model,
                                                  const std::string& stage) {
  if (views.size() < 4)
    return core::Error{stage + " needs at least 4 accepted views, got " +
                       std::to_string(views.size())};
  if (model != core::DistortionModel::kFisheye && model != core::DistortionModel::kRadialTangential)
    return core::Error{"calibration: choose the fisheye or radial-tangential model"};
  const auto pts = boardPoints(board);
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) image.push_back(toCv(v));
  const cv::Size size(width_px, height_px);
  EyeCalibrationResult out;
  const auto calibrate = [&](const Subset& sub, const cv::TermCriteria& criteria, bool keep) {
    const std::vector<std::vector<cv::Point3f>> object(sub.size(), pts);
    const auto img = pick(image, sub);
    cv::Mat K, D;
    std::vector<cv::Mat> rvecs, tvecs;
    double rms;
    if (model == core::DistortionModel::kFisheye)
      rms = cv::fisheye::calibrate(
          object, img, size, K, D, rvecs, tvecs,
          cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW, criteria);
    else
      rms = cv::calibrateCamera(object, img, size, K, D, rvecs, tvecs, 0, criteria);
    if (keep) {
      out.rms_px = rms;
      out.intrinsics = fromCv(K, D, width_px, height_px, model);
    }
  };
  Subset active = allOf(views.size());
  const Step full = [&](const Subset& sub) { calibrate(sub, kCriteria, true); };
  const Step solo = [&](const Subset& sub) { calibrate(sub, kInitialisationOnly, false); };
  if (auto st = runDroppingViews(active, full, solo, stage, out.dropped); !st) return st.error();
  return out;
}

}  // namespace

core::Result<EyeCalibrationResult> calibrateEye(const std::vector<BoardView>& views,
                                                const BoardSpec& board, int width_px, int height_px,
                                                core::DistortionModel model) {
  return calibrateEyeIn(views, board, width_px, height_px, model, "calibration");
}

core::Result<StereoCalibrationResult> calibrateStereo(const std::vector<BoardView>& left,
                                                      const std::vector<BoardView>& right,
                                                      const BoardSpec& board, int w, int h,
                                                      core::DistortionModel model) {
  if (left.size() != right.size())
    return core::Error{"stereo calibration needs the same number of left and right views"};
  StereoCalibrationResult result;
  // Each eye on the pairs still in; a view one eye drops leaves the pair out of both, so the
  // other eye is calibrated again until neither drops anything.
  Subset active = allOf(left.size());
  core::Result<EyeCalibrationResult> l = core::Error{""}, r = core::Error{""};
  for (bool changed = true; changed;) {
    changed = false;
    for (int eye = 0; eye < 2 && !changed; ++eye) {
      const char* name = eye == 0 ? "left eye" : "right eye";
      auto cal = calibrateEyeIn(pick(eye == 0 ? left : right, active), board, w, h, model,
                                std::string(name) + " calibration");
      if (!cal) return cal.error();
      if (!cal->dropped.empty()) {
        Subset positions;
        for (const auto& d : cal->dropped) {
          result.dropped.push_back({active[d.index], std::string(name) + ": " + d.reason});
          positions.push_back(d.index);
        }
        std::sort(positions.rbegin(), positions.rend());
        for (std::size_t p : positions)
          active.erase(active.begin() + static_cast<std::ptrdiff_t>(p));
        changed = true;
      }
      (eye == 0 ? l : r) = std::move(cal);
    }
  }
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
  std::vector<std::vector<cv::Point2f>> il, ir;
  for (std::size_t i = 0; i < left.size(); ++i) {
    il.push_back(toCv(left[i]));
    ir.push_back(toCv(right[i]));
  }
  const cv::Size size(w, h);
  cv::Mat R, T;
  core::StereoCalibration& c = result.calibration;
  const auto stereo = [&](const Subset& sub, const cv::TermCriteria& criteria, bool keep) {
    const std::vector<std::vector<cv::Point3f>> object(sub.size(), pts);
    const auto a = pick(il, sub), b = pick(ir, sub);
    cv::Mat k1 = K1.clone(), d1 = D1.clone(), k2 = K2.clone(), d2 = D2.clone(), r_, t_, e_, f_;
    double rms;
    if (model == core::DistortionModel::kFisheye)
      rms = cv::fisheye::stereoCalibrate(object, a, b, k1, d1, k2, d2, size, r_, t_,
                                         cv::fisheye::CALIB_FIX_INTRINSIC, criteria);
    else
      rms = cv::stereoCalibrate(object, a, b, k1, d1, k2, d2, size, r_, t_, e_, f_,
                                cv::CALIB_FIX_INTRINSIC, criteria);
    if (keep) {
      c.rms_px = rms;
      R = r_;
      T = t_;
    }
  };
  const Step full = [&](const Subset& sub) { stereo(sub, kStereoCriteria, true); };
  const Step solo = [&](const Subset& sub) { stereo(sub, kInitialisationOnly, false); };
  std::vector<DroppedView> stereo_dropped;
  if (auto st = runDroppingViews(active, full, solo, "stereo calibration", stereo_dropped); !st)
    return st.error();
  for (auto& d : stereo_dropped) result.dropped.push_back({d.index, "stereo: " + d.reason});
  cv::Mat R1, R2, P1, P2, Q;
  try {
    if (model == core::DistortionModel::kFisheye)
      cv::fisheye::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q,
                                 cv::CALIB_ZERO_DISPARITY, size);
    else
      cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY);
  } catch (const cv::Exception& e) {
    return core::Error{"stereo rectification failed: " + e.msg};
  }
  T.convertTo(T, CV_64F);
  c.left = {l->intrinsics, toEigen(R1)};
  c.right = {r->intrinsics, toEigen(R2)};
  c.left_rms_px = l->rms_px;
  c.right_rms_px = r->rms_px;
  c.right_from_left_mm = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  c.origin = "periscope calibrate";
  return result;
}

}  // namespace periscope::capture
