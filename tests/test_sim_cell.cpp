// tests/test_sim_cell.cpp — the simulated cell's virtual camera: pose -> picture geometry.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "camera_pose_test_support.h"
#include "capture/frame_code.h"
#include "core/pose.h"
#include "renderer/headless_context.h"
#include "renderer/shader_library.h"
#include "simcell/gl_virtual_camera.h"
#include "simcell/virtual_camera.h"
#include "simcell/virtual_camera_source.h"

namespace periscope::simcell {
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

// PSNR of two frames of the same geometry, over every byte.
double framePsnrDb(const core::StereoFrame& a, const core::StereoFrame& b) {
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  double se = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const double d = double(a.pixels[i]) - double(b.pixels[i]);
    se += d * d;
  }
  const double mse = se / static_cast<double>(a.pixels.size());
  return mse == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 / mse);
}

// Fraction of bytes that differ by more than `tolerance` levels.
double fractionOff(const core::StereoFrame& a, const core::StereoFrame& b, int tolerance) {
  std::size_t off = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    if (std::abs(int(a.pixels[i]) - int(b.pixels[i])) > tolerance) ++off;
  return double(off) / static_cast<double>(a.pixels.size());
}

class GlCell : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ctx = renderer::HeadlessContext::create();
    ASSERT_TRUE(ctx.ok()) << ctx.error().message;
    context_ = std::move(*ctx);
  }
  std::unique_ptr<renderer::HeadlessContext> context_;
};

TEST_F(GlCell, MatchesTheCpuRayCasterOverManyPosesAndScales) {
  // Judged on poses and a rectified calibration the shader was not written against.
  for (double scale : {0.5, 1.0}) {
    auto cal = core::scaledCalibration(core::approximateOvrvisionCalibration(), scale);
    cal.right.R_rect_cam =
        Eigen::AngleAxisd(core::degToRad(1.5), Eigen::Vector3d::UnitY()).toRotationMatrix();
    VirtualCamera cpu(cal, defaultCellScene());
    auto gl = GlVirtualCamera::create(cal, defaultCellScene());
    ASSERT_TRUE(gl.ok()) << gl.error().message;
    core::StereoFrame a, b;
    for (const auto& [pos, pitch, yaw] :
         {std::tuple{Eigen::Vector3d(300, 0, 700), 10.0, 0.0},
          std::tuple{Eigen::Vector3d(200, -300, 900), 25.0, 20.0},
          std::tuple{Eigen::Vector3d(500, 400, 500), -5.0, -35.0},
          std::tuple{Eigen::Vector3d(-400, 100, 1200), 40.0, 170.0}}) {
      const Eigen::Isometry3d T = lookingForward(pos, pitch, yaw);
      cpu.render(T, a);
      (*gl)->render(T, b);
      ASSERT_EQ(a.width_px, b.width_px);
      ASSERT_EQ(a.height_px, b.height_px);
      ASSERT_EQ(b.format, core::PixelFormat::kBgr8);
      const double psnr = framePsnrDb(a, b);
      std::printf("  GL vs CPU cell, scale %.1f, yaw %.0f pitch %.0f: %.1f dB, %.4f%% off > 2\n",
                  scale, yaw, pitch, psnr, 100 * fractionOff(a, b, 2));
      EXPECT_GE(psnr, 35.0) << "yaw " << yaw << " pitch " << pitch;
      // Only pixels on an edge (float vs double) may differ by more than rounding.
      EXPECT_LT(fractionOff(a, b, 2), 0.01) << "yaw " << yaw << " pitch " << pitch;
    }
  }
}

TEST_F(GlCell, ObjectAppearsWhereTheCameraModelSays) {
  const auto cal = core::approximateOvrvisionCalibration();
  const Eigen::Vector3d sphere(1200, 150, 600);
  auto gl = GlVirtualCamera::create(cal, oneRedSphere(sphere));
  ASSERT_TRUE(gl.ok()) << gl.error().message;
  core::StereoFrame f;
  for (double yaw : {-20.0, 15.0}) {
    const Eigen::Isometry3d T = lookingForward({300, 0, 700}, 5, yaw);
    (*gl)->render(T, f);
    auto c = redCentroid(f);
    ASSERT_TRUE(c.has_value()) << yaw;
    const Eigen::Vector3d left_eye = T * Eigen::Vector3d(-30, 0, 0);
    auto expected =
        core::projectRay(cal.left.intrinsics, T.linear().transpose() * (sphere - left_eye));
    ASSERT_TRUE(expected.has_value());
    EXPECT_LT((*c - *expected).norm(), 2.0) << "yaw " << yaw;
  }
}

TEST_F(GlCell, AnEmptySceneCompilesAndShowsOnlySky) {
  Scene empty;
  empty.floor_half_size_mm = 0;
  const auto cal = core::scaledCalibration(core::approximateOvrvisionCalibration(), 0.25);
  auto gl = GlVirtualCamera::create(cal, empty);
  ASSERT_TRUE(gl.ok()) << gl.error().message;
  VirtualCamera cpu(cal, empty);
  core::StereoFrame a, b;
  cpu.render(lookingForward({0, 0, 700}, 30), a);
  (*gl)->render(lookingForward({0, 0, 700}, 30), b);
  EXPECT_LT(fractionOff(a, b, 1), 1e-3);
}

TEST_F(GlCell, ABrokenShaderFileIsNamedWithTheDriverLog) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_cell_shaders_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(renderer::sourceShaderDirectory() / "fullscreen.vert",
                             dir / "fullscreen.vert",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "sim_cell.frag") << "#version 330 core\nvoid main() { no_such_call(); }\n";
  auto gl =
      GlVirtualCamera::create(core::approximateOvrvisionCalibration(), defaultCellScene(), dir);
  ASSERT_FALSE(gl.ok());
  EXPECT_NE(gl.error().message.find("sim_cell.frag"), std::string::npos) << gl.error().message;
  EXPECT_NE(gl.error().message.find("no_such_call"), std::string::npos) << gl.error().message;
  std::filesystem::remove_all(dir);
}

TEST(VirtualCameraSource, GlCellKeepsFrameCodeTimestampAndPose) {
  // The capture thread draws with its own context; this thread has none.
  const auto cal = core::scaledCalibration(core::approximateOvrvisionCalibration(), 0.5);
  core::PoseHistory history;
  const Eigen::Isometry3d T = test::toolLookingAlongBaseX();
  const core::TimestampNs t0 = core::Clock::nowNs();
  history.push(core::Pose::fromTransform(T, t0));
  history.push(core::Pose::fromTransform(T, t0 + core::sToNs(60)));
  for (bool use_gl : {true, false}) {
    simcell::VirtualCameraOptions o;
    o.fps_hz = 30;
    o.code_cell_px = 6;
    o.use_gl = use_gl;
    simcell::VirtualCameraSource source(cal, history, o);
    core::FrameMailbox mailbox;
    source.start(mailbox);
    EXPECT_EQ(source.name().find("GL") != std::string::npos, use_gl) << source.name();
    core::StereoFrame f;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int got = 0;
    while (got < 3 && std::chrono::steady_clock::now() < deadline) {
      if (mailbox.takeNewest(f)) {
        ++got;
        const auto codes = capture::findFrameCodes(capture::viewOf(f));
        ASSERT_EQ(codes.size(), 2u) << "use_gl " << use_gl;
        EXPECT_EQ(codes[0].code.capture_ns, f.capture_ns);
        EXPECT_EQ(codes[0].code.frame_number, f.sequence);
        EXPECT_GE(f.capture_ns, t0);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_EQ(got, 3) << "use_gl " << use_gl;
    source.stop();
    // The picture is the arm's pose at capture: the same as the CPU reference from that pose.
    VirtualCamera cpu(cal, defaultCellScene());
    core::StereoFrame ref;
    cpu.render(simcell::opticalFromCameraTool(T), ref);
    capture::FrameCodeLayout layout;
    layout.cell_px = o.code_cell_px;
    ASSERT_TRUE(
        capture::drawFrameCode(ref, {f.capture_ns, static_cast<std::uint32_t>(f.sequence)}, layout)
            .ok());
    EXPECT_GE(framePsnrDb(ref, f), 35.0) << "use_gl " << use_gl;
  }
}

}  // namespace
}  // namespace periscope::simcell
