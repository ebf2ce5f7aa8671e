// tests/test_capture_calibration.cpp — calibration for real: chessboard views rendered through
// a known camera model (core::unprojectPixel per pixel, intersected with the board plane) are
// calibrated with OpenCV and must give back the model; plus calibration file round trips.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/board_calibration.h"
#include "capture/calibration_file.h"
#include "capture/calibration_session.h"
#include "step_source.h"
#include "test_support.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 400, kH = 300, kSuper = 4;  // small eye, 4x4 supersampling

core::CameraIntrinsics trueFisheye() {
  core::CameraIntrinsics k;
  k.width_px = kW;
  k.height_px = kH;
  k.fx_px = 210;
  k.fy_px = 212;
  k.cx_px = 201.5;
  k.cy_px = 148.0;
  k.model = core::DistortionModel::kFisheye;
  k.distortion = {0.04, -0.015, 0.004, -0.001};
  return k;
}

// Unit rays for every sub-pixel sample, computed once per camera.
std::vector<Eigen::Vector3d> rayMap(const core::CameraIntrinsics& k) {
  std::vector<Eigen::Vector3d> rays(static_cast<std::size_t>(kW * kH * kSuper * kSuper));
  std::size_t i = 0;
  for (int y = 0; y < kH * kSuper; ++y)
    for (int x = 0; x < kW * kSuper; ++x) {
      const Eigen::Vector2d px((x + 0.5) / kSuper - 0.5, (y + 0.5) / kSuper - 0.5);
      const auto ray = core::unprojectPixel(k, px);
      rays[i++] = ray ? *ray : Eigen::Vector3d(0, 0, -1);
    }
  return rays;
}

// A board pose: p_cam = R * p_board + t (board z = 0 plane; x along rows, y down columns).
struct Pose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

cv::Mat renderBoard(const std::vector<Eigen::Vector3d>& rays, const BoardSpec& b,
                    const Pose& pose) {
  cv::Mat img(kH, kW, CV_8UC1);
  const Eigen::Vector3d n = pose.R.col(2);
  const double nt = n.dot(pose.t);
  const double s = b.square_mm;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double sum = 0;
      for (int sy = 0; sy < kSuper; ++sy)
        for (int sx = 0; sx < kSuper; ++sx) {
          const auto& d =
              rays[static_cast<std::size_t>((y * kSuper + sy) * kW * kSuper + x * kSuper + sx)];
          double v = 128;  // background
          const double nd = n.dot(d);
          if (std::abs(nd) > 1e-9 && nt / nd > 0) {
            const Eigen::Vector3d p = pose.R.transpose() * ((nt / nd) * d - pose.t);
            // Squares span [-s, inner_columns * s] x [-s, inner_rows * s], a white margin of one
            // square around them.
            const double u = p.x() / s + 1, w = p.y() / s + 1;
            if (u >= -1 && u < b.inner_columns + 2 && w >= -1 && w < b.inner_rows + 2) {
              const bool inside =
                  u >= 0 && u < b.inner_columns + 1 && w >= 0 && w < b.inner_rows + 1;
              const bool dark =
                  inside &&
                  ((static_cast<int>(std::floor(u)) + static_cast<int>(std::floor(w))) % 2 == 0);
              v = dark ? 30 : 225;
            }
          }
          sum += v;
        }
      img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(sum / (kSuper * kSuper) + 0.5);
    }
  cv::GaussianBlur(img, img, {3, 3}, 0.5);  // a little optical blur
  return img;
}

// Board poses spread over the view (centre, corners, tilted), so the distortion is observed.
std::vector<Pose> viewPoses(const BoardSpec& b) {
  std::vector<Pose> poses;
  const double bw = (b.inner_columns - 1) * b.square_mm, bh = (b.inner_rows - 1) * b.square_mm;
  const double tilts[][3] = {{0, 0, 0},     {25, 0, 0},     {-25, 0, 0},   {0, 25, 0},
                             {0, -25, 0},   {15, 15, 10},   {-15, 20, -8}, {20, -15, 5},
                             {-20, -20, 0}, {10, 30, 15},   {-30, 10, -5}, {5, -30, 20},
                             {30, 30, 0},   {-10, -10, 30}, {0, 15, -25},  {20, -30, 0},
                             {20, 30, 0},   {-20, -30, 0},  {-20, 30, 0}};
  const double shifts[][2] = {{0, 0},      {-60, -40}, {60, -40},  {-60, 40}, {60, 40},
                              {-80, 0},    {80, 0},    {0, -55},   {0, 55},   {-40, 20},
                              {40, -20},   {-70, 45},  {70, -45},  {30, 30},  {-30, -30},
                              {-125, -85}, {125, -85}, {-125, 85}, {125, 85}};
  for (int i = 0; i < 19; ++i) {
    const double deg = M_PI / 180;
    Pose p;
    p.R = (Eigen::AngleAxisd(tilts[i][2] * deg, Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(tilts[i][1] * deg, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(tilts[i][0] * deg, Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
    // Board centre at (shift, 230 mm ahead).
    const Eigen::Vector3d centre(shifts[i][0], shifts[i][1], 230);
    p.t = centre - p.R * Eigen::Vector3d(bw / 2, bh / 2, 0);
    poses.push_back(p);
  }
  return poses;
}

BoardSpec testBoard() {
  return {7, 5, 20.0};
}

std::vector<BoardView> detectAll(const std::vector<cv::Mat>& images, int* rejected = nullptr) {
  std::vector<BoardView> views;
  for (const auto& img : images) {
    auto v = detectBoard(img.data, img.cols, img.rows, img.step, testBoard());
    if (v)
      views.push_back(*v);
    else if (rejected)
      ++*rejected;
  }
  return views;
}

TEST(BoardCalibration, RecoversAKnownFisheyeCamera) {
  const auto truth = trueFisheye();
  const auto rays = rayMap(truth);
  std::vector<cv::Mat> images;
  for (const auto& pose : viewPoses(testBoard()))
    images.push_back(renderBoard(rays, testBoard(), pose));
  int rejected = 0;
  const auto views = detectAll(images, &rejected);
  ASSERT_GE(views.size(), 15u) << rejected << " of 19 rendered views were rejected";
  auto result = calibrateEye(views, testBoard(), kW, kH, core::DistortionModel::kFisheye);
  ASSERT_TRUE(result.ok()) << result.error().message;
  const auto& k = result->intrinsics;
  // Stated tolerance: focal lengths within 0.5 %, principal point within 1 px, RMS under
  // 0.25 px, and the recovered lens within 0.3 px of the true one wherever the views saw the
  // board (inside the largest radius from the principal point that a detected corner reached;
  // beyond it the distortion polynomial is unconstrained by any data).
  double covered_px = 0;
  for (const auto& v : views)
    for (const auto& c : v.corners_px)
      covered_px = std::max(covered_px, std::hypot(c.x() - truth.cx_px, c.y() - truth.cy_px));
  EXPECT_GT(covered_px, 0.7 * std::hypot(kW / 2.0, kH / 2.0)) << "views must reach the corners";
  EXPECT_LT(result->rms_px, 0.25);
  std::printf(
      "recovered fx %.3f fy %.3f cx %.3f cy %.3f k %.5f %.5f %.5f %.5f rms %.4f (%zu views)\n",
      k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.distortion[0], k.distortion[1], k.distortion[2],
      k.distortion[3], result->rms_px, views.size());
  EXPECT_NEAR(k.fx_px, truth.fx_px, 0.005 * truth.fx_px);
  EXPECT_NEAR(k.fy_px, truth.fy_px, 0.005 * truth.fy_px);
  EXPECT_NEAR(k.cx_px, truth.cx_px, 1.0);
  EXPECT_NEAR(k.cy_px, truth.cy_px, 1.0);
  double worst_px = 0;
  for (int y = 10; y < kH; y += 20)
    for (int x = 10; x < kW; x += 20) {
      if (std::hypot(x - truth.cx_px, y - truth.cy_px) > covered_px) continue;
      const auto ray = core::unprojectPixel(truth, {x, y});
      ASSERT_TRUE(ray);
      const auto px = core::projectRay(k, *ray);
      ASSERT_TRUE(px) << "pixel " << x << "," << y;
      const double e = (*px - Eigen::Vector2d(x, y)).norm();
      worst_px = std::max(worst_px, e);
    }
  EXPECT_LT(worst_px, 0.3) << "recovered lens deviates from the true one";
}

TEST(BoardCalibration, StereoPairRecoversTheBaseline) {
  const auto truth = trueFisheye();
  const auto rays = rayMap(truth);
  const Eigen::Vector3d baseline(-60, 0, 0);  // right camera 60 mm to the right: T = -60 mm in x
  std::vector<cv::Mat> left, right;
  for (const auto& pose : viewPoses(testBoard())) {
    left.push_back(renderBoard(rays, testBoard(), pose));
    Pose r = pose;
    r.t = pose.t + baseline;
    right.push_back(renderBoard(rays, testBoard(), r));
  }
  std::vector<BoardView> l, r;
  for (std::size_t i = 0; i < left.size(); ++i) {
    auto vl = detectBoard(left[i].data, kW, kH, left[i].step, testBoard());
    auto vr = detectBoard(right[i].data, kW, kH, right[i].step, testBoard());
    if (vl && vr) {
      l.push_back(*vl);
      r.push_back(*vr);
    }
  }
  ASSERT_GE(l.size(), 8u);
  auto result = calibrateStereo(l, r, testBoard(), kW, kH, core::DistortionModel::kFisheye);
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_TRUE(result->dropped.empty());
  const core::StereoCalibration* c = &result->calibration;
  EXPECT_LT(c->rms_px, 0.3);
  EXPECT_GT(c->left_rms_px, 0);
  EXPECT_GT(c->right_rms_px, 0);
  EXPECT_NEAR(c->right_from_left_mm.x(), -60, 0.6);
  EXPECT_NEAR(c->right_from_left_mm.y(), 0, 0.6);
  EXPECT_NEAR(c->right_from_left_mm.z(), 0, 1.0);
  // Rectification rotations are proper rotations.
  EXPECT_NEAR(c->left.R_rect_cam.determinant(), 1, 1e-6);
  EXPECT_NEAR(c->right.R_rect_cam.determinant(), 1, 1e-6);
}

// A view that breaks OpenCV 4.6's fisheye initialisation: InitExtrinsics asserts
// "fabs(norm_u1) > 0" when a view's initial pose comes out NaN. Real off-axis views reach it
// through a diverging homography refinement, but only on a knife edge of their exact corner
// positions; a NaN corner (what a faulty detector or a corrupt view file would give) reaches the
// same assertion every time. That OpenCV alone fails on the set is asserted, so the test cannot
// pass on a view that is not degenerate.
BoardView degenerateView(BoardView good) {
  good.corners_px[17].x() = std::numeric_limits<float>::quiet_NaN();
  return good;
}

bool plainFisheyeFails(const std::vector<BoardView>& views, const BoardSpec& b) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) {
    std::vector<cv::Point3f> o;
    for (int r = 0; r < b.inner_rows; ++r)
      for (int c = 0; c < b.inner_columns; ++c)
        o.emplace_back(static_cast<float>(c * b.square_mm), static_cast<float>(r * b.square_mm), 0);
    object.push_back(o);
    std::vector<cv::Point2f> i;
    for (const auto& p : v.corners_px) i.emplace_back(p.x(), p.y());
    image.push_back(i);
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  try {
    cv::fisheye::calibrate(object, image, cv::Size(kW, kH), K, D, rv, tv,
                           cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW);
  } catch (const cv::Exception&) {
    return true;
  }
  return false;
}

TEST(BoardCalibration, ADegenerateViewIsDroppedByNameAndFisheyeCalibrationSucceeds) {
  const auto truth = trueFisheye();
  const auto rays = rayMap(truth);
  const auto board = testBoard();
  // 12 good stereo views (right eye 60 mm over) with the degenerate one at position 4.
  std::vector<Pose> poses = viewPoses(board);
  poses.resize(12);
  std::vector<BoardView> left, right;
  for (const auto& pose : poses) {
    Pose r = pose;
    r.t += Eigen::Vector3d(-60, 0, 0);
    const cv::Mat li = renderBoard(rays, board, pose), ri = renderBoard(rays, board, r);
    auto l = detectBoard(li.data, kW, kH, li.step, board);
    auto rv = detectBoard(ri.data, kW, kH, ri.step, board);
    if (l && rv) {
      left.push_back(*l);
      right.push_back(*rv);
    }
  }
  ASSERT_GE(left.size(), 10u);
  const std::size_t bad = 4;
  left.insert(left.begin() + bad, degenerateView(left[2]));
  right.insert(right.begin() + bad, degenerateView(right[2]));
  ASSERT_TRUE(plainFisheyeFails(left, board)) << "OpenCV alone fails on this set";

  auto eye = calibrateEye(left, board, kW, kH, core::DistortionModel::kFisheye);
  ASSERT_TRUE(eye.ok()) << eye.error().message;
  ASSERT_EQ(eye->dropped.size(), 1u);
  EXPECT_EQ(eye->dropped[0].index, bad);
  EXPECT_NE(eye->dropped[0].reason.find("initialisation fails on this view"), std::string::npos)
      << eye->dropped[0].reason;
  EXPECT_NE(eye->dropped[0].reason.find("InitExtrinsics"), std::string::npos)
      << eye->dropped[0].reason;
  EXPECT_LT(eye->rms_px, 0.25);
  EXPECT_NEAR(eye->intrinsics.fx_px, truth.fx_px, 0.01 * truth.fx_px);

  // Stereo: the pair leaves both eyes; per-eye RMS comes back next to the stereo RMS.
  auto stereo = calibrateStereo(left, right, board, kW, kH, core::DistortionModel::kFisheye);
  ASSERT_TRUE(stereo.ok()) << stereo.error().message;
  ASSERT_EQ(stereo->dropped.size(), 1u);
  EXPECT_EQ(stereo->dropped[0].index, bad);
  EXPECT_EQ(stereo->dropped[0].reason.rfind("left eye: initialisation fails", 0), 0u)
      << stereo->dropped[0].reason;
  const auto& c = stereo->calibration;
  EXPECT_GT(c.left_rms_px, 0);
  EXPECT_LT(c.left_rms_px, 0.3);
  EXPECT_GT(c.right_rms_px, 0);
  EXPECT_LT(c.right_rms_px, 0.3);
  EXPECT_LT(c.rms_px, 0.3);
  EXPECT_NEAR(c.right_from_left_mm.x(), -60, 1.0);
}

TEST(BoardCalibration, RejectsPartialAndBlurryViewsWithAReason) {
  const auto rays = rayMap(trueFisheye());
  cv::Mat partial = renderBoard(rays, testBoard(), viewPoses(testBoard())[0]);
  partial(cv::Rect(kW / 2 + 20, 0, kW / 2 - 20, kH)).setTo(128);  // right part of the board hidden
  auto p = detectBoard(partial.data, kW, kH, partial.step, testBoard());
  ASSERT_FALSE(p.ok());
  EXPECT_TRUE(p.error().message.find("partial") != std::string::npos) << p.error().message;

  cv::Mat blurry = renderBoard(rays, testBoard(), viewPoses(testBoard())[0]);
  cv::GaussianBlur(blurry, blurry, {0, 0}, 3.5);
  auto b = detectBoard(blurry.data, kW, kH, blurry.step, testBoard());
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(b.error().message.find("blurry") != std::string::npos ||
              b.error().message.find("not found") != std::string::npos)
      << b.error().message;
  const cv::Mat sharp = renderBoard(rays, testBoard(), viewPoses(testBoard())[0]);
  EXPECT_TRUE(detectBoard(sharp.data, kW, kH, sharp.step, testBoard()).ok());
  EXPECT_FALSE(calibrateEye({}, testBoard(), kW, kH, core::DistortionModel::kFisheye).ok());
}

core::StereoCalibration sampleCalibration() {
  core::StereoCalibration c;
  c.left.intrinsics = trueFisheye();
  c.right.intrinsics = trueFisheye();
  c.right.intrinsics.cx_px = 199.25;
  c.right.intrinsics.model = core::DistortionModel::kRadialTangential;
  c.right.intrinsics.distortion = {-0.3, 0.1, 0.001, -0.002, 0.01, 0.2, 0.03, 0.004};
  c.left.R_rect_cam =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
  c.right_from_left_mm = {-61.2, 0.75, 1.7};
  c.rms_px = 0.31;
  c.left_rms_px = 0.21;
  c.right_rms_px = 0.23;
  c.origin = "unit test";
  return c;
}

TEST(CalibrationFile, YamlRoundTripsExactly) {
  const fs::path dir = periscope::test::freshTempDir("calib");
  const auto file = dir / "stereo.yaml";
  const auto c = sampleCalibration();
  ASSERT_TRUE(saveStereoCalibration(c, file).ok());
  auto back = loadStereoCalibration(file);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->origin, "unit test");
  EXPECT_DOUBLE_EQ(back->rms_px, 0.31);
  EXPECT_DOUBLE_EQ(back->left_rms_px, 0.21);
  EXPECT_DOUBLE_EQ(back->right_rms_px, 0.23);
  EXPECT_TRUE(back->right_from_left_mm.isApprox(c.right_from_left_mm, 1e-12));
  EXPECT_TRUE(back->left.R_rect_cam.isApprox(c.left.R_rect_cam, 1e-12));
  EXPECT_EQ(back->left.intrinsics.model, core::DistortionModel::kFisheye);
  EXPECT_EQ(back->right.intrinsics.model, core::DistortionModel::kRadialTangential);
  EXPECT_DOUBLE_EQ(back->right.intrinsics.cx_px, 199.25);
  for (int i = 0; i < 8; ++i)
    EXPECT_DOUBLE_EQ(back->right.intrinsics.distortion[i], c.right.intrinsics.distortion[i]);
  for (int i = 0; i < 4; ++i)
    EXPECT_DOUBLE_EQ(back->left.intrinsics.distortion[i], c.left.intrinsics.distortion[i]);
}

TEST(CalibrationFile, ErrorsNameTheFileAndKey) {
  const fs::path dir = periscope::test::freshTempDir("calib");
  auto missing = loadStereoCalibration(dir / "absent.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("absent.yaml does not exist"), std::string::npos);
  const auto file = dir / "partial.yaml";
  ASSERT_TRUE(saveStereoCalibration(sampleCalibration(), file).ok());
  // Drop the right eye's camera matrix.
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const auto right = text.find("right:");
  const auto km = text.find("camera_matrix", right);
  ASSERT_NE(km, std::string::npos);
  text.replace(km, 13, "camera_matrik");
  std::ofstream(file) << text;
  auto bad = loadStereoCalibration(file);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("right.camera_matrix"), std::string::npos)
      << bad.error().message;
  std::ofstream(dir / "garbage.yaml") << "this: [is not: closed\n";
  EXPECT_FALSE(loadStereoCalibration(dir / "garbage.yaml").ok());
}

TEST(CalibrationFile, ImportsOvrvisionProConfWithTheSdksScaling) {
  const fs::path dir = periscope::test::freshTempDir("calib");
  const auto file = dir / "ovrvisionpro_conf.xml";
  {
    cv::FileStorage fs(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_XML);
    fs << "Mode" << 1 << "Exposure" << 12960 << "Gain" << 8;
    fs << "LeftCameraInstric" << (cv::Mat_<double>(3, 3) << 900, 0, 640, 0, 901, 480, 0, 0, 1);
    fs << "RightCameraInstric" << (cv::Mat_<double>(3, 3) << 905, 0, 630, 0, 906, 470, 0, 0, 1);
    fs << "LeftCameraDistortion"
       << (cv::Mat_<double>(1, 8) << -0.3, 0.1, 0.001, 0.002, 0.01, 0.05, 0.02, 0.003);
    fs << "RightCameraDistortion" << (cv::Mat_<double>(1, 8) << -0.31, 0.11, 0, 0, 0.02, 0, 0, 0);
    fs << "R1" << cv::Mat::eye(3, 3, CV_64F) << "R2" << cv::Mat::eye(3, 3, CV_64F);
    fs << "T" << (cv::Mat_<double>(1, 3) << -61.25, 0.76, 1.69);
    fs << "FocalPoint" << (cv::Mat_<float>(1, 1) << 427.99f);
  }
  auto c = loadAnyCalibration(file, 640, 480);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->left.intrinsics.model, core::DistortionModel::kRadialTangential);
  EXPECT_DOUBLE_EQ(c->left.intrinsics.fx_px, 450);  // 900 * 0.5 for a 640-wide eye
  EXPECT_DOUBLE_EQ(c->left.intrinsics.cx_px, 320);  // 640 * 640 / 1280
  EXPECT_DOUBLE_EQ(c->right.intrinsics.cy_px, 235);
  EXPECT_DOUBLE_EQ(c->left.intrinsics.distortion[7], 0.003);
  EXPECT_DOUBLE_EQ(c->right_from_left_mm.x(), -61.25);
}

// `periscope calibrate` end to end: a PNG folder of side-by-side stereo board views (as
// `periscope record` writes) in, a calibration YAML the renderer can load out.
TEST(CalibrateCommand, StereoRecordingToYaml) {
  const fs::path dir = periscope::test::freshTempDir("calib_cli");
  fs::create_directories(dir / "views");
  const auto rays = rayMap(trueFisheye());
  const auto poses = viewPoses(testBoard());
  for (std::size_t i = 0; i < 12; ++i) {
    Pose right = poses[i];
    right.t += Eigen::Vector3d(-60, 0, 0);
    cv::Mat both, gray;
    cv::hconcat(renderBoard(rays, testBoard(), poses[i]), renderBoard(rays, testBoard(), right),
                gray);
    cv::cvtColor(gray, both, cv::COLOR_GRAY2BGR);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu.png", i);
    cv::imwrite((dir / "views" / name).string(), both);
  }
  const auto yaml = dir / "calibration.yaml";
  const auto [exit_code, out] =
      test::runPeriscope("calibrate --input " + (dir / "views").string() +
                         " --columns 7 --rows 5 --square-mm 20 --views 12 -o " + yaml.string());
  ASSERT_TRUE(exit_code == 0) << out;
  EXPECT_NE(out.find("over 12 views"), std::string::npos) << "every recorded view is used: " << out;
  auto c = loadStereoCalibration(yaml);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_LT(c->rms_px, 0.5);
  EXPECT_GT(c->left_rms_px, 0) << "per-eye RMS is stored";
  EXPECT_GT(c->right_rms_px, 0);
  EXPECT_NE(out.find("left eye"), std::string::npos) << out;
  EXPECT_NEAR(c->left.intrinsics.fx_px, trueFisheye().fx_px, 0.01 * trueFisheye().fx_px);
  EXPECT_NEAR(c->right_from_left_mm.x(), -60, 1.0);
  EXPECT_EQ(c->left.intrinsics.width_px, kW);
}

// capture's calibration session on a recording's frames (no binary): every frame is tried, a
// boardless one is rejected by its number, the rest calibrate, and the origin names the views.
TEST(CalibrationSession, CalibratesARecordingAndNamesEachView) {
  const auto rays = rayMap(trueFisheye());
  const auto poses = viewPoses(testBoard());
  std::vector<core::StereoFrame> frames;
  for (std::size_t i = 0; i < 9; ++i) {
    Pose right = poses[i];
    right.t += Eigen::Vector3d(-60, 0, 0);
    cv::Mat gray;
    cv::hconcat(renderBoard(rays, testBoard(), poses[i]), renderBoard(rays, testBoard(), right),
                gray);
    if (i == 4) gray.setTo(128);  // view 5: no board
    core::StereoFrame f;
    f.resize(gray.cols, gray.rows, core::PixelFormat::kGray8);
    for (int y = 0; y < gray.rows; ++y) std::memcpy(f.row(y), gray.ptr(y), f.strideBytes());
    frames.push_back(std::move(f));
  }
  test::StepSource source(std::move(frames), core::SourceState::kEnded);
  CalibrationSessionOptions o;
  o.board = testBoard();
  o.views = 25;
  o.live = false;
  o.source_label = "views.mkv";
  std::vector<std::string> lines;
  const CalibrationSession s = calibrateFromSource(
      source, o, [&](NoteLevel, const std::string& line) { lines.push_back(line); });
  ASSERT_EQ(s.outcome, CalibrationOutcome::kCalibrated) << s.error;
  EXPECT_EQ(s.tried, 9);
  EXPECT_EQ(s.used, 8u);
  ASSERT_GE(lines.size(), 9u);
  EXPECT_EQ(lines[0].rfind("view 1 accepted (1/25), edge rise ", 0), 0u) << lines[0];
  EXPECT_EQ(lines[4].rfind("view 5 rejected: left: ", 0), 0u) << lines[4];
  EXPECT_EQ(s.calibration.origin, "periscope calibrate, 8 views of views.mkv");
  EXPECT_LT(s.calibration.rms_px, 0.5);
  EXPECT_NEAR(s.calibration.right_from_left_mm.x(), -60, 1.0);
  const std::string summary = calibrationSummary(s);
  EXPECT_EQ(summary.rfind("stereo RMS ", 0), 0u) << summary;
  EXPECT_NE(summary.find(" over 8 views (left eye "), std::string::npos) << summary;
  EXPECT_NE(summary.find(", baseline "), std::string::npos) << summary;
  EXPECT_EQ(summary.substr(summary.size() - 3), " mm") << summary;
}

// A missing input fails at once, naming the file, and writes nothing.
TEST(CalibrateCommand, AMissingInputFailsAtOnce) {
  const fs::path dir = fs::temp_directory_path() /
                       ("periscope_test_capture_calib_missing_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto missing = test::runPeriscope("calibrate --input " + (dir / "absent.mkv").string() +
                                          " -o " + (dir / "x.yaml").string());
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("absent.mkv does not exist"), std::string::npos) << missing.out;
  EXPECT_FALSE(fs::exists(dir / "x.yaml"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace periscope::capture
