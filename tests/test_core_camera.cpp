// tests/test_core_camera.cpp — core camera model against OpenCV's own projection functions.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "core/camera_model.h"
#include "core/pose.h"
#include "core/stereo_frame.h"

namespace periscope::core {
namespace {

CameraIntrinsics fisheyeCam() {
  CameraIntrinsics c = approximateOvrvisionIntrinsics();
  c.distortion = {0.08, -0.02, 0.004, -0.0005, 0, 0, 0, 0};
  return c;
}

CameraIntrinsics radtanCam() {
  CameraIntrinsics c;
  c.model = DistortionModel::kRadialTangential;
  c.fx_px = 520;
  c.fy_px = 515;
  c.cx_px = 322.5;
  c.cy_px = 241.0;
  c.distortion = {-0.28, 0.09, 0.0012, -0.0007, -0.012, 0.0, 0.0, 0.0};
  return c;
}

std::vector<cv::Point3d> randomRays(int n, double max_angle_rad, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ang(0, max_angle_rad), az(-kPi, kPi);
  std::vector<cv::Point3d> rays;
  for (int i = 0; i < n; ++i) {
    const double t = ang(rng), a = az(rng);
    rays.emplace_back(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
  }
  return rays;
}

TEST(CameraModel, FisheyeMatchesOpenCv) {
  const CameraIntrinsics c = fisheyeCam();
  const auto rays = randomRays(2000, 1.2, 1);
  cv::Matx33d K(c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1);
  cv::Vec4d D(c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3]);
  std::vector<cv::Point2d> expected;
  cv::fisheye::projectPoints(rays, expected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    auto px = projectRay(c, {rays[i].x, rays[i].y, rays[i].z});
    ASSERT_TRUE(px.has_value());
    ASSERT_NEAR(px->x(), expected[i].x, 1e-6) << i;
    ASSERT_NEAR(px->y(), expected[i].y, 1e-6) << i;
  }
}

TEST(CameraModel, RadialTangentialMatchesOpenCv) {
  const CameraIntrinsics c = radtanCam();
  const auto rays = randomRays(2000, 0.7, 2);
  cv::Matx33d K(c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1);
  std::vector<double> D(c.distortion.begin(), c.distortion.end());
  std::vector<cv::Point2d> expected;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, expected);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    auto px = projectRay(c, {rays[i].x, rays[i].y, rays[i].z});
    ASSERT_TRUE(px.has_value());
    ASSERT_NEAR(px->x(), expected[i].x, 1e-6) << i;
    ASSERT_NEAR(px->y(), expected[i].y, 1e-6) << i;
  }
}

TEST(CameraModel, UnprojectInvertsProjectInsideTheImage) {
  for (const CameraIntrinsics& c : {fisheyeCam(), radtanCam(), CameraIntrinsics{}}) {
    for (int y = 0; y < c.height_px; y += 16) {
      for (int x = 0; x < c.width_px; x += 16) {
        auto ray = unprojectPixel(c, {double(x), double(y)});
        ASSERT_TRUE(ray.has_value()) << x << "," << y;
        auto px = projectRay(c, *ray);
        ASSERT_TRUE(px.has_value());
        ASSERT_NEAR(px->x(), x, 1e-7);
        ASSERT_NEAR(px->y(), y, 1e-7);
      }
    }
  }
}

TEST(CameraModel, BackwardRaysDoNotProject) {
  EXPECT_FALSE(projectRay(fisheyeCam(), {0, 0, -1}).has_value());
  EXPECT_FALSE(projectRay(radtanCam(), {1, 0, 0}).has_value());
  auto centre = projectRay(fisheyeCam(), {0, 0, 1});
  ASSERT_TRUE(centre.has_value());
  EXPECT_DOUBLE_EQ(centre->x(), fisheyeCam().cx_px);
}

TEST(CameraModel, ScaledIntrinsicsSeeTheSameRayAtTheScaledPixel) {
  const CameraIntrinsics full = fisheyeCam();
  const CameraIntrinsics half = scaledIntrinsics(full, 0.5);
  EXPECT_EQ(half.width_px, 320);
  EXPECT_EQ(half.height_px, 240);
  for (const Eigen::Vector3d& ray :
       {Eigen::Vector3d(0.1, -0.2, 1), Eigen::Vector3d(-0.6, 0.3, 1)}) {
    auto a = projectRay(full, ray), b = projectRay(half, ray);
    ASSERT_TRUE(a && b);
    // Pixel edges scale exactly: (p + 0.5) * s - 0.5.
    EXPECT_NEAR(b->x(), (a->x() + 0.5) * 0.5 - 0.5, 1e-9);
    EXPECT_NEAR(b->y(), (a->y() + 0.5) * 0.5 - 0.5, 1e-9);
  }
  const StereoCalibration s = scaledCalibration(approximateOvrvisionCalibration(), 0.5);
  EXPECT_EQ(s.right.intrinsics.width_px, 320);
}

TEST(StereoFrame, ResizeReusesCapacity) {
  StereoFrame f;
  f.resize(1280, 480, PixelFormat::kBgr8);
  EXPECT_EQ(f.sizeBytes(), 1280u * 480u * 3u);
  EXPECT_EQ(f.eyeWidthPx(), 640);
  const auto* data = f.pixels.data();
  f.resize(1280, 480, PixelFormat::kYuyv);
  EXPECT_EQ(f.pixels.size(), 1280u * 480u * 2u);
  EXPECT_EQ(f.pixels.data(), data);
  EXPECT_STREQ(pixelFormatName(PixelFormat::kYuyv), "YUYV");
}

}  // namespace
}  // namespace periscope::core
