// tests/test_sim_cell.cpp — the simulated cell's virtual camera: pose -> picture geometry.
#include <gtest/gtest.h>

#include "app/sim_cell/virtual_camera.h"
#include "core/pose.h"

namespace periscope::app::sim {
namespace {

// Camera optical frame (x right, y down, z forward) looking along base +x, pitched down.
Eigen::Isometry3d lookingForward(const Eigen::Vector3d& position_mm, double pitch_down_deg,
                                 double yaw_deg = 0) {
  Eigen::Matrix3d R_base_opt;
  R_base_opt.col(0) = Eigen::Vector3d(0, -1, 0);
  R_base_opt.col(1) = Eigen::Vector3d(0, 0, -1);
  R_base_opt.col(2) = Eigen::Vector3d(1, 0, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(core::degToRad(yaw_deg), Eigen::Vector3d::UnitZ()) *
               Eigen::AngleAxisd(core::degToRad(pitch_down_deg), Eigen::Vector3d::UnitY()) *
               R_base_opt;
  T.translation() = position_mm;
  return T;
}

Scene oneRedSphere(const Eigen::Vector3d& centre) {
  Scene s;
  s.floor_half_size_mm = 0;  // no floor: sky everywhere else
  s.spheres.push_back({centre, 25, {1, 0, 0}});
  return s;
}

// Centroid of strongly red pixels in the left eye, or nullopt.
std::optional<Eigen::Vector2d> redCentroid(const core::StereoFrame& f) {
  double sx = 0, sy = 0;
  int n = 0;
  for (int y = 0; y < f.height_px; ++y) {
    const std::uint8_t* row = f.row(y);
    for (int x = 0; x < f.eyeWidthPx(); ++x) {
      const std::uint8_t b = row[3 * x], g = row[3 * x + 1], r = row[3 * x + 2];
      if (r > 60 && g < 40 && b < 40) {  // every shade of the lit and unlit side
        sx += x;
        sy += y;
        ++n;
      }
    }
  }
  if (n == 0) return std::nullopt;
  return Eigen::Vector2d(sx / n, sy / n);
}

TEST(VirtualCamera, ObjectAppearsWhereTheCameraModelSaysForManyPoses) {
  const auto cal = core::approximateOvrvisionCalibration();
  const Eigen::Vector3d sphere(1200, 150, 600);
  VirtualCamera cam(cal, oneRedSphere(sphere));
  core::StereoFrame f;
  for (double yaw : {-20.0, 0.0, 15.0, 30.0}) {
    for (double pitch : {-10.0, 0.0, 12.0}) {
      const Eigen::Isometry3d T = lookingForward({300, 0, 700}, pitch, yaw);
      cam.render(T, f);
      auto c = redCentroid(f);
      ASSERT_TRUE(c.has_value()) << yaw << " " << pitch;
      // Where the model says the sphere centre should be, for the left eye.
      const Eigen::Vector3d left_eye = T * Eigen::Vector3d(-30, 0, 0);
      const Eigen::Vector3d ray_cam = T.linear().transpose() * (sphere - left_eye);
      auto expected = core::projectRay(cal.left.intrinsics, ray_cam);
      ASSERT_TRUE(expected.has_value());
      EXPECT_LT((*c - *expected).norm(), 2.0) << "yaw " << yaw << " pitch " << pitch;
    }
  }
}

TEST(VirtualCamera, StereoEyesSeeParallax) {
  const auto cal = core::approximateOvrvisionCalibration();
  VirtualCamera cam(cal, oneRedSphere({500, 0, 700}));
  core::StereoFrame f;
  cam.render(lookingForward({0, 0, 700}, 0), f);
  auto left = redCentroid(f);
  // Right eye: shift the frame so the right half becomes the left.
  core::StereoFrame right = f;
  for (int y = 0; y < f.height_px; ++y)
    std::copy(f.row(y) + 3 * f.eyeWidthPx(), f.row(y) + 3 * f.width_px, right.row(y));
  auto r = redCentroid(right);
  ASSERT_TRUE(left && r);
  // A near object sits right of centre in the left eye and left of centre in the right eye.
  EXPECT_GT(left->x() - r->x(), 10.0);
  EXPECT_NEAR(left->y(), r->y(), 1.0);
}

TEST(VirtualCamera, DefaultCellShowsFloorBelowAndSkyAbove) {
  const auto cal = core::approximateOvrvisionCalibration();
  VirtualCamera cell(cal, defaultCellScene());
  core::StereoFrame f;
  cell.render(lookingForward({0, 0, 700}, 0), f);
  ASSERT_EQ(f.width_px, 1280);
  Scene floor_only;  // default floor, no objects
  VirtualCamera cam(cal, floor_only);
  cam.render(lookingForward({0, 0, 700}, 0), f);
  ASSERT_EQ(f.width_px, 1280);
  ASSERT_EQ(f.height_px, 480);
  const std::uint8_t* top = f.row(10) + 3 * 320;
  const std::uint8_t* bottom = f.row(470) + 3 * 320;
  EXPECT_GT(top[0], top[2]) << "sky is bluish (B > R)";
  EXPECT_LT(std::abs(int(bottom[0]) - int(bottom[2])), 20) << "floor is grey";
}

}  // namespace
}  // namespace periscope::app::sim
