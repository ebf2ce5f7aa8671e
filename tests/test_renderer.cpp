// tests/test_renderer.cpp — lens model and mapping invariants (pure C++), and the GPU path on
// real GL (EGL headless, Mesa llvmpipe here) against the CPU reference.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "core/camera_model.h"
#include "core/config_edit.h"
#include "renderer/display_clock.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/frame_timing.h"
#include "renderer/headless_context.h"
#include "renderer/lens_model.h"
#include "renderer/lens_tuning.h"
#include "renderer/renderer_config.h"
#include "renderer/shader_library.h"
#include "renderer/surface.h"
#include "renderer_test_support.h"

namespace periscope::renderer {
namespace {

constexpr double kDeg = M_PI / 180.0;

using test::smallCalibration;

// A pinhole camera and a lens-free screen whose pixels are the camera's: display (x, y) of
// each eye looks exactly along camera pixel (x, y).
struct OneToOne {
  HmdProfile profile;
  core::StereoCalibration calibration;
};
OneToOne oneToOne(int eye_w, int eye_h) {
  OneToOne o;
  const double pixel_m = 0.001;
  o.profile = flatProfile();
  o.profile.h_resolution_px = 2 * eye_w;
  o.profile.v_resolution_px = eye_h;
  o.profile.h_screen_size_m = 2 * eye_w * pixel_m;
  o.profile.v_screen_size_m = eye_h * pixel_m;
  o.profile.lens_separation_m = o.profile.h_screen_size_m / 2;
  o.profile.lens_vpos_m = o.profile.v_screen_size_m / 2;
  const double f_px = 50;
  o.profile.eye_to_screen_m = f_px * pixel_m;
  o.calibration = smallCalibration();
  for (auto* eye : {&o.calibration.left, &o.calibration.right}) {
    auto& c = eye->intrinsics;
    c.model = core::DistortionModel::kNone;
    c.width_px = eye_w;
    c.height_px = eye_h;
    c.fx_px = c.fy_px = f_px;
    c.cx_px = eye_w / 2.0 - 0.5;
    c.cy_px = eye_h / 2.0 - 0.5;
  }
  return o;
}

DistortionSetup setupOrDie(const HmdProfile& p, const core::StereoCalibration& c,
                           const ViewOptions& v = {}) {
  auto s = makeDistortionSetup(p, c, v);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? *s : DistortionSetup{};
}

ViewOptions rotated() {
  ViewOptions v;
  v.delta_R[0] = viewRotationFromYawPitchRollDeg(8, -4, 3);
  v.delta_R[1] = viewRotationFromYawPitchRollDeg(-6, 5, -2);
  v.alignment_deg = {1.5, -1.0};
  return v;
}

// Synthetic: colour gradients with a checkerboard (sharp edges, every channel different).
core::StereoFrame syntheticFrame(int w, int h, core::PixelFormat fmt) {
  core::StereoFrame f;
  f.resize(w, h, fmt);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool check = ((x / 8) + (y / 8)) % 2 == 0;
      const int r = (x * 255) / w, g = (y * 255) / h, b = check ? 230 : 25;
      std::uint8_t* p = f.row(y) + core::bytesPerPixel(fmt) * x;
      switch (fmt) {
        case core::PixelFormat::kRgb8:
          p[0] = static_cast<std::uint8_t>(r), p[1] = static_cast<std::uint8_t>(g),
          p[2] = static_cast<std::uint8_t>(b);
          break;
        case core::PixelFormat::kBgr8:
        case core::PixelFormat::kBgra8:
          p[0] = static_cast<std::uint8_t>(b), p[1] = static_cast<std::uint8_t>(g),
          p[2] = static_cast<std::uint8_t>(r);
          if (fmt == core::PixelFormat::kBgra8) p[3] = 255;
          break;
        case core::PixelFormat::kGray8:
          p[0] = static_cast<std::uint8_t>((r + b) / 2);
          break;
        case core::PixelFormat::kYuyv:
          p[0] = static_cast<std::uint8_t>(16 + (r * 219) / 255);  // Y
          p[1] = static_cast<std::uint8_t>(x % 2 == 0 ? 128 + (g - 128) / 2 : 128 + (b - 128) / 2);
          break;
      }
    }
  }
  return f;
}

// Recorded-style: smooth shading, blurred noise texture and a few hard object edges.
core::StereoFrame recordedStyleFrame(int w, int h) {
  core::StereoFrame f;
  f.resize(w, h, core::PixelFormat::kBgr8);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(-20, 20);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int eye_x = x % (w / 2);
      const double shade = 0.5 + 0.5 * std::sin(eye_x * 0.05) * std::cos(y * 0.07);
      const bool object = std::hypot(eye_x - w / 4.0, y - h / 2.0) < h / 5.0;
      std::uint8_t* p = f.row(y) + 3 * x;
      for (int c = 0; c < 3; ++c) {
        const int base = object ? 200 - 50 * c : static_cast<int>(60 + 120 * shade) + 20 * c;
        p[c] = static_cast<std::uint8_t>(std::clamp(base + noise(rng) / 4, 0, 255));
      }
    }
  }
  return f;
}

// ---- pure C++: lens and mapping ----

TEST(LensModel, Dk2GeometryFromScreenAndLensSeparation) {
  const HmdProfile p = dk2Profile();
  ASSERT_TRUE(validateProfile(p).ok());
  const EyeLens left = eyeLens(p, Eye::kLeft), right = eyeLens(p, Eye::kRight);
  EXPECT_EQ(left.viewport_w_px, 960);
  EXPECT_EQ(right.viewport_x0_px, 960);
  // Lens centres are lens_separation apart on the whole screen.
  const double left_screen_x = left.center_m.x();
  const double right_screen_x = p.h_screen_size_m / 2 + right.center_m.x();
  EXPECT_NEAR(right_screen_x - left_screen_x, p.lens_separation_m, 1e-12);
  EXPECT_NEAR(left.center_m.y(), p.v_screen_size_m / 2, 1e-12);
  EXPECT_NEAR(left.warp_scale_m, p.lens_separation_m / 2, 1e-12);
  // The DK2's coefficients sum to 1: at r = 1 the lens neither magnifies nor shrinks.
  const Eigen::Vector2d c = lensCenterPx(left);
  const double r1_px = left.warp_scale_m / left.viewport_m.x() * left.viewport_w_px;
  const Eigen::Vector2d ray = lensRay(left, c + Eigen::Vector2d(0, r1_px), 1);
  EXPECT_NEAR(ray.y(), left.warp_scale_m / left.eye_to_screen_m, 1e-9);
}

TEST(LensModel, LensCentreMapsToPrincipalPoint) {
  const auto calib = smallCalibration();
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib);
  for (int e = 0; e < 2; ++e) {
    const EyeMapping& m = s.eyes[static_cast<std::size_t>(e)];
    const Eigen::Vector2d c = lensCenterPx(m.lens) + Eigen::Vector2d(m.lens.viewport_x0_px, 0);
    for (int ch = 0; ch < 3; ++ch) {
      const auto sample = mapDisplayPixel(s, c, ch);
      ASSERT_TRUE(sample.has_value());
      EXPECT_NEAR(sample->frame_px.x(), m.camera.cx_px + m.camera_x0_px, 1e-9) << e << ch;
      EXPECT_NEAR(sample->frame_px.y(), m.camera.cy_px, 1e-9);
    }
  }
}

TEST(LensModel, IdentityLensAndPinholeIsAPureResample) {
  const OneToOne o = oneToOne(40, 30);
  ViewOptions v;
  v.edge_fade_px = 0;
  const auto s = setupOrDie(o.profile, o.calibration, v);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 80; ++x) {
      const auto sample = mapDisplayPixel(s, Eigen::Vector2d(x, y), 1);
      ASSERT_TRUE(sample.has_value()) << x << "," << y;
      EXPECT_NEAR(sample->frame_px.x(), x, 1e-9);
      EXPECT_NEAR(sample->frame_px.y(), y, 1e-9);
    }
  }
  const core::StereoFrame in = syntheticFrame(80, 30, core::PixelFormat::kRgb8);
  RgbImage out;
  ASSERT_TRUE(renderReference(s, in, out).ok());
  EXPECT_EQ(out.rgb, in.pixels);  // same bytes: a resample at pixel centres changes nothing
}

TEST(LensModel, YawRotationMovesTheViewByThatAngle) {
  const auto calib = smallCalibration();  // fisheye camera: angles, not pixels, must agree
  for (double yaw_deg : {-12.0, 5.0, 15.0}) {
    ViewOptions v;
    v.delta_R[0] = v.delta_R[1] = viewRotationFromYawPitchRollDeg(yaw_deg, 0, 0);
    const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib, v);
    const Eigen::Vector2d c = lensCenterPx(s.eyes[0].lens);
    const auto sample = mapDisplayPixel(s, c, 1);
    ASSERT_TRUE(sample.has_value());
    const auto ray = core::unprojectPixel(calib.left.intrinsics, sample->frame_px);
    ASSERT_TRUE(ray.has_value());
    EXPECT_NEAR(std::atan2(ray->x(), ray->z()) / kDeg, yaw_deg, 1e-6);  // positive looks right
    EXPECT_NEAR(ray->y(), 0, 1e-9);
    // A feature seen at display angle a (off-centre) is seen at a - yaw after the rotation.
    const Eigen::Vector2d off = c + Eigen::Vector2d(40, 0);
    const Eigen::Vector2d t = lensRay(s.eyes[0].lens, off, 1);
    const double display_angle_deg = std::atan(t.x()) / kDeg;
    const auto moved = mapDisplayPixel(s, off, 1);
    ASSERT_TRUE(moved.has_value());
    const auto moved_ray = core::unprojectPixel(calib.left.intrinsics, moved->frame_px);
    ASSERT_TRUE(moved_ray.has_value());
    EXPECT_NEAR(std::atan2(moved_ray->x(), moved_ray->z()) / kDeg, display_angle_deg + yaw_deg,
                1e-6);
  }
}

TEST(LensModel, PitchPositiveLooksUp) {
  const auto calib = smallCalibration();
  ViewOptions v;
  v.delta_R[0] = v.delta_R[1] = viewRotationFromYawPitchRollDeg(0, 10, 0);
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib, v);
  const auto sample = mapDisplayPixel(s, lensCenterPx(s.eyes[0].lens), 1);
  ASSERT_TRUE(sample.has_value());
  EXPECT_LT(sample->frame_px.y(), calib.left.intrinsics.cy_px - 10);  // image y is down
}

TEST(LensModel, BarrelPreDistortionBowsStraightLinesOutward) {
  // A vertical line in the undistorted view (constant tangent x) is drawn on the display as a
  // curve farthest from the lens centre on the centre row: barrel, which the DK2's pincushion
  // lens straightens again.
  const EyeLens lens = eyeLens(dk2Profile(), Eye::kLeft);
  const Eigen::Vector2d c = lensCenterPx(lens);
  const double target_tan = 0.4;
  auto columnFor = [&](double y) {
    double lo = c.x(), hi = lens.viewport_w_px * 2.0;
    for (int i = 0; i < 100; ++i) {
      const double mid = (lo + hi) / 2;
      (lensRay(lens, {mid, y}, 1).x() < target_tan ? lo : hi) = mid;
    }
    return lo - c.x();
  };
  double previous = columnFor(c.y());
  for (double dy : {100.0, 200.0, 300.0, 400.0}) {
    const double x = columnFor(c.y() + dy);
    EXPECT_LT(x, previous) << dy;
    EXPECT_NEAR(x, columnFor(c.y() - dy), 1e-6);  // symmetric about the lens centre row
    previous = x;
  }
  // Magnification falls with radius: source radius / display radius grows.
  const double k1 = lensRay(lens, c + Eigen::Vector2d(100, 0), 1).norm() / 100;
  const double k2 = lensRay(lens, c + Eigen::Vector2d(400, 0), 1).norm() / 400;
  EXPECT_GT(k2, k1);
}

TEST(LensModel, ChromaticAberrationSpreadsRedInsideBlueOutside) {
  const EyeLens lens = eyeLens(dk2Profile(), Eye::kLeft);
  const Eigen::Vector2d p = lensCenterPx(lens) + Eigen::Vector2d(300, 200);
  const double r = lensRay(lens, p, 0).norm(), g = lensRay(lens, p, 1).norm(),
               b = lensRay(lens, p, 2).norm();
  EXPECT_NEAR(r / g, 0.985, 1e-12);
  EXPECT_NEAR(b / g, 1.015, 1e-12);
}

TEST(LensModel, OutsideTheCameraImageIsBlack) {
  const auto calib = smallCalibration();
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib);
  EXPECT_FALSE(mapDisplayPixel(s, {0, 0}, 1).has_value());  // DK2 corner: beyond the camera
  core::StereoFrame white;
  white.resize(320, 120, core::PixelFormat::kBgr8);
  std::fill(white.pixels.begin(), white.pixels.end(), 255);
  RgbImage out;
  ASSERT_TRUE(renderReference(s, white, out).ok());
  EXPECT_EQ(out.at(0, 0)[1], 0);
  EXPECT_EQ(out.at(319, 179)[1], 0);
  const Eigen::Vector2d c = lensCenterPx(s.eyes[1].lens);
  EXPECT_EQ(out.at(160 + static_cast<int>(c.x()), static_cast<int>(c.y()))[1], 255);
}

TEST(LensModel, EdgeFadeRampsOverTheConfiguredWidth) {
  const OneToOne o = oneToOne(40, 30);
  ViewOptions v;
  v.edge_fade_px = 4;
  const auto s = setupOrDie(o.profile, o.calibration, v);
  EXPECT_NEAR(mapDisplayPixel(s, {0, 15}, 1)->weight, 0.0, 1e-9);
  EXPECT_NEAR(mapDisplayPixel(s, {2, 15}, 1)->weight, 0.5, 1e-9);
  EXPECT_NEAR(mapDisplayPixel(s, {20, 15}, 1)->weight, 1.0, 1e-9);
  EXPECT_NEAR(mapDisplayPixel(s, {41, 15}, 1)->weight, 0.25, 1e-9);  // right eye's left edge
}

TEST(LensModel, AlignmentTurnsOneEyeOnly) {
  const auto calib = smallCalibration();
  ViewOptions v;
  v.alignment_deg = {3.0, 0.0};
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib, v);
  const auto left = mapDisplayPixel(s, lensCenterPx(s.eyes[0].lens), 1);
  const auto right = mapDisplayPixel(s, lensCenterPx(s.eyes[1].lens) + Eigen::Vector2d(160, 0), 1);
  ASSERT_TRUE(left && right);
  const auto ray = core::unprojectPixel(calib.left.intrinsics, left->frame_px);
  EXPECT_NEAR(std::atan2(ray->x(), ray->z()) / kDeg, 3.0, 1e-6);
  EXPECT_NEAR(right->frame_px.x(), 160 + calib.right.intrinsics.cx_px, 1e-9);
}

TEST(LensModel, RectificationRotationIsApplied) {
  auto calib = smallCalibration();
  // R_rect_cam turns raw-camera rays into the rectified frame; the eye looks along the
  // rectified axis, so the raw camera sees it at R_rect_cam^T * z.
  calib.left.R_rect_cam = viewRotationFromYawPitchRollDeg(4, 0, 0);
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib);
  const auto sample = mapDisplayPixel(s, lensCenterPx(s.eyes[0].lens), 1);
  const auto ray = core::unprojectPixel(calib.left.intrinsics, sample->frame_px);
  EXPECT_NEAR(std::atan2(ray->x(), ray->z()) / kDeg, -4.0, 1e-6);
}

TEST(LensModel, BadProfilesAndFramesAreNamed) {
  HmdProfile p = dk2Profile();
  p.lens_separation_m = 0.2;
  auto st = validateProfile(p);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("lens separation"), std::string::npos);
  p = dk2Profile();
  p.h_resolution_px = 1921;
  ASSERT_FALSE(validateProfile(p).ok());
  EXPECT_NE(validateProfile(p).error().message.find("1921x1080"), std::string::npos);

  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), smallCalibration());
  core::StereoFrame wrong;
  wrong.resize(640, 480, core::PixelFormat::kBgr8);
  RgbImage out;
  auto r = renderReference(s, wrong, out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("640x480"), std::string::npos);
  EXPECT_NE(r.error().message.find("320x120"), std::string::npos);
}

TEST(LensModel, HmdConfigResolvesProfilesAndOverrides) {
  HmdConfig c;
  c.profile = HmdProfileKind::kFlat;
  auto p = resolveHmdProfile(c);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->distortion_k[3], 1.0);
  c.profile = HmdProfileKind::kDk2;
  c.lens_separation_m = 0.064;
  p = resolveHmdProfile(c);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->lens_separation_m, 0.064);
}

TEST(LensTuning, KeysStepAndSaveBackToTheConfigFile) {
  const HmdProfile p = dk2Profile();
  RendererConfig rc;
  LensTuning t = tuningFrom(p, rc);
  EXPECT_EQ(t.lens_separation_m, 0.0635);
  EXPECT_NEAR(t.warp_scale_m, 0.03175, 1e-12);
  applyTuningKey(t, TuningKey::kSeparationUp);
  applyTuningKey(t, TuningKey::kWarpDown);
  applyTuningKey(t, TuningKey::kLeftAlignUp);
  applyTuningKey(t, TuningKey::kRightAlignDown);
  EXPECT_NEAR(t.lens_separation_m, 0.064, 1e-12);
  EXPECT_NEAR(t.warp_scale_m, 0.03125, 1e-12);
  EXPECT_NEAR(t.alignment_deg[0], 0.1, 1e-12);
  EXPECT_NEAR(t.alignment_deg[1], -0.1, 1e-12);
  EXPECT_NEAR(eyeLens(tunedProfile(p, t), Eye::kLeft).warp_scale_m, 0.03125, 1e-12);

  const auto file = std::filesystem::temp_directory_path() /
                    ("periscope_tuning_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(file) << "[log]\nlevel = 'debug'\n[hmd]\nprofile = 'dk2'\n";
  ASSERT_TRUE(saveTuning(file, t).ok());
  auto back = core::loadConfigFile(file);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ((*back)["log"]["level"].value_or(std::string()), "debug");  // other keys kept
  EXPECT_EQ((*back)["hmd"]["profile"].value_or(std::string()), "dk2");
  EXPECT_NEAR((*back)["hmd"]["lens_separation_m"].value_or(0.0), 0.064, 1e-12);
  EXPECT_NEAR((*back)["renderer"]["alignment_deg"][1].value_or(0.0), -0.1, 1e-12);
  // And the saved file reads back through the config binder.
  core::ConfigBinder b(&*back);
  HmdConfig hmd;
  RendererConfig rend;
  auto hs = b.section("hmd", "");
  bindHmdConfig(hs, hmd);
  auto rs = b.section("renderer", "");
  bindRendererConfig(rs, rend);
  EXPECT_NEAR(hmd.lens_separation_m, 0.064, 1e-12);
  EXPECT_NEAR(rend.alignment_deg[0], 0.1, 1e-12);
  std::filesystem::remove(file);
  EXPECT_FALSE(saveTuning("/nonexistent/dir/p.toml", t).ok());
}

namespace {
std::vector<std::string> fileLines(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
std::string fileText(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

// S in the HUD on the repository's own periscope.toml: the three tuned values change on their
// own lines, every other line (all comments included) is the same, in the same order.
TEST(LensTuning, SaveKeepsEveryCommentAndChangesOnlyTheTunedLines) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("periscope_tuning_keep_" + std::to_string(::getpid()) + ".toml");
  std::filesystem::copy_file(std::filesystem::path(PERISCOPE_SOURCE_DIR) / "periscope.toml", file,
                             std::filesystem::copy_options::overwrite_existing);
  const auto before = fileLines(file);
  LensTuning t;
  t.lens_separation_m = 0.064;
  t.warp_scale_m = 0.03125;
  t.alignment_deg = {0.1, -0.1};
  ASSERT_TRUE(saveTuning(file, t).ok());
  const auto after = fileLines(file);
  ASSERT_EQ(after.size(), before.size());
  int changed = 0, comments = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (!before[i].empty() && before[i][0] == '#') ++comments;
    if (before[i] == after[i]) continue;
    ++changed;
    const std::string key = before[i].substr(0, before[i].find('='));
    EXPECT_TRUE(key == "lens_separation_m " || key == "warp_scale_m " || key == "alignment_deg ")
        << "line " << i + 1 << " changed: '" << before[i] << "' -> '" << after[i] << "'";
    EXPECT_EQ(after[i].substr(0, key.size()), key);
  }
  EXPECT_EQ(changed, 3);
  EXPECT_GT(comments, 100);
  auto back = core::loadConfigFile(file);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ((*back)["hmd"]["lens_separation_m"].value_or(0.0), 0.064);
  EXPECT_EQ((*back)["hmd"]["warp_scale_m"].value_or(0.0), 0.03125);
  EXPECT_EQ((*back)["renderer"]["alignment_deg"][1].value_or(0.0), -0.1);
  // Saving the same tuning again changes nothing at all.
  const std::string once = fileText(file);
  ASSERT_TRUE(saveTuning(file, t).ok());
  EXPECT_EQ(fileText(file), once);
  // Only what changed is touched: one step of one key is one line.
  t.alignment_deg[0] = 0.2;
  ASSERT_TRUE(saveTuning(file, t).ok());
  const auto third = fileLines(file);
  int third_changed = 0;
  for (std::size_t i = 0; i < after.size(); ++i) third_changed += after[i] != third[i];
  EXPECT_EQ(third_changed, 1);
  std::filesystem::remove(file);
}

TEST(LensTuning, SaveEditsHandWrittenLayoutsInPlace) {
  // Trailing comments, a multi-line array, a missing key, a missing table.
  const std::string text =
      "# my headset\n"
      "[hmd]  # the lens\n"
      "profile = 'dk2'\n"
      "lens_separation_m=0.06   # measured with a ruler\n"
      "\n"
      "# alignment below\n"
      "[renderer]\n"
      "alignment_deg = [\n"
      "  0.0,\n"
      "  0.0,\n"
      "]  # per eye\n"
      "pbo_count = 3\n";
  auto edited = core::editTomlText(text, {{"hmd", "lens_separation_m", "0.064"},
                                          {"hmd", "warp_scale_m", "0.03"},
                                          {"renderer", "alignment_deg", "[ 0.1, -0.1 ]"},
                                          {"display", "vsync", "true"}});
  ASSERT_TRUE(edited.ok()) << edited.error().message;
  EXPECT_EQ(*edited,
            "# my headset\n"
            "[hmd]  # the lens\n"
            "profile = 'dk2'\n"
            "lens_separation_m=0.064   # measured with a ruler\n"
            "warp_scale_m = 0.03\n"
            "\n"
            "# alignment below\n"
            "[renderer]\n"
            "alignment_deg = [ 0.1, -0.1 ]  # per eye\n"
            "pbo_count = 3\n"
            "\n"
            "[display]\n"
            "vsync = true\n");
  // A file that does not parse, or a table written inline, is refused and left alone.
  EXPECT_FALSE(core::editTomlText("[hmd\n", {{"hmd", "warp_scale_m", "0.03"}}).ok());
  const auto file = std::filesystem::temp_directory_path() /
                    ("periscope_tuning_inline_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(file) << "hmd = { profile = 'dk2' }  # inline\n";
  LensTuning t;
  t.lens_separation_m = 0.064;
  auto st = saveTuning(file, t);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find(file.string()), std::string::npos) << st.error().message;
  EXPECT_EQ(fileText(file), "hmd = { profile = 'dk2' }  # inline\n");
  std::filesystem::remove(file);
  EXPECT_EQ(core::tomlDouble(1.0), "1.0");
  EXPECT_EQ(core::tomlDouble(0.064), "0.064");
}

#if PERISCOPE_WITH_OPENHMD  // without it: tests/test_build_features.cpp
TEST(LensModel, OpenHmdProfileReadsTheLiveDeviceList) {
  // OpenHMD always lists its built-in non-hardware devices (external sensor, dummy HMD), so
  // device 0 exists without a headset; its properties must form a valid profile.
  auto p = openHmdProfile(0);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->name.rfind("openhmd:", 0), 0u) << p->name;
  EXPECT_TRUE(validateProfile(*p).ok());
  std::printf("  %s: %dx%d, %.5f x %.5f m, sep %.4f m, K %.3f %.3f %.3f %.3f\n", p->name.c_str(),
              p->h_resolution_px, p->v_resolution_px, p->h_screen_size_m, p->v_screen_size_m,
              p->lens_separation_m, p->distortion_k[0], p->distortion_k[1], p->distortion_k[2],
              p->distortion_k[3]);
  auto missing = openHmdProfile(63);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("device 63 requested"), std::string::npos)
      << missing.error().message;
}
#endif

TEST(FrameTiming, VsyncMonitorCountsLongIntervals) {
  VsyncMonitor m(75.0);
  const core::DurationNs period = m.periodNs();
  core::TimestampNs t = 1'000'000'000;
  EXPECT_FALSE(m.onSwap(t));
  EXPECT_FALSE(m.onSwap(t += period));
  EXPECT_FALSE(m.onSwap(t += period + period / 3));  // late but the same refresh
  EXPECT_TRUE(m.onSwap(t += 2 * period));            // one refresh repeated
  EXPECT_EQ(m.missedCount(), 1);
}

TEST(DisplayClock, PredictsOneRefreshAheadThenFollowsTheMeasuredPace) {
  const core::DurationNs latency = 3 * core::kNsPerMs;
  DisplayClock clock(100.0, latency);  // 10 ms refresh
  const core::DurationNs period = clock.periodNs();
  ASSERT_EQ(period, 10 * core::kNsPerMs);
  core::TimestampNs t = 5'000'000'000;
  // Before any present: one refresh from now, plus scan-out.
  EXPECT_EQ(clock.predictDisplayNs(t), t + period + latency);
  // A loop that keeps up: one refresh after the last present.
  for (int i = 0; i < 20; ++i) clock.onPresent(t += period);
  EXPECT_EQ(clock.predictDisplayNs(t + 1), t + period + latency);
  // A loop that presents every third refresh: the smoothed interval grows towards 30 ms, and
  // the prediction follows it rather than the nominal refresh.
  for (int i = 0; i < 40; ++i) clock.onPresent(t += 3 * period);
  EXPECT_NEAR(clock.frameIntervalNs(), 3.0 * double(period), 0.01 * double(period));
  EXPECT_NEAR(double(clock.predictDisplayNs(t + 1) - t), 3.0 * double(period) + double(latency),
              0.05 * double(period));
  // Drawing long after the last present: never a display time in the past, and on the refresh
  // grid of the last present.
  const core::TimestampNs late = t + 100 * period + period / 2;
  const core::TimestampNs predicted = clock.predictDisplayNs(late) - latency;
  EXPECT_GE(predicted, late);
  EXPECT_LT(predicted, late + period);
}

TEST(Surface, HeadlessPresentsBlackOnTheRefreshGridAndHasNoWindow) {
  DisplayConfig d;
  d.mode = DisplayMode::kHeadless;
  d.window_width_px = 64;
  d.window_height_px = 32;
  d.refresh_hz = 50;  // 20 ms
  auto s = openSurface(d);
  if (!s.ok() && s.error().message.find("EGL") != std::string::npos)
    GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  Surface& surface = **s;
  EXPECT_EQ(surface.widthPx(), 64);
  EXPECT_EQ(surface.heightPx(), 32);
  EXPECT_EQ(surface.window(), nullptr);
  EXPECT_EQ(surface.x11WindowId(), 0u);
  const SurfaceEvents events = surface.pollEvents();
  EXPECT_FALSE(events.close_requested);
  EXPECT_TRUE(events.keys.empty());
  const core::TimestampNs start_ns = core::Clock::nowNs();
  FrameTiming timing;
  for (int i = 0; i < 5; ++i) {
    surface.beginFrame();
    surface.present(timing);
    EXPECT_GE(timing.swap_ns, start_ns);
    surface.waitForNextRefresh();
  }
  // Five frames wait for four refreshes at least (generous: the machine may be loaded).
  EXPECT_GE(core::Clock::nowNs() - start_ns, 4 * 20 * core::kNsPerMs);
  RgbImage image;
  ASSERT_TRUE(surface.readBack(image).ok());
  ASSERT_EQ(image.width_px, 64);
  ASSERT_EQ(image.height_px, 32);
  for (int y = 0; y < 32; y += 7)
    for (int x = 0; x < 64; x += 9) EXPECT_EQ(image.at(x, y)[0] + image.at(x, y)[1], 0);
}

// The renderer logs through the program's spdlog (the shared library, as the app and this test
// link it): its lines take the app's pattern, level and sinks. Compiled without spdlog's
// compiled-library define, the renderer had a header-only registry of its own, and its
// "display: ..." line bypassed all three (it printed with spdlog's default pattern).
TEST(Surface, TheRendererLogsThroughTheProgramsLogger) {
  std::ostringstream captured;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(captured);
  auto& sinks = spdlog::default_logger()->sinks();
  sinks.push_back(sink);
  DisplayConfig d;
  d.mode = DisplayMode::kHeadless;
  d.window_width_px = 16;
  d.window_height_px = 16;
  auto s = openSurface(d);
  sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
  if (!s.ok() && s.error().message.find("EGL") != std::string::npos)
    GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(captured.str().find("display: headless 16x16"), std::string::npos)
      << "the renderer's log line did not reach the default logger: \"" << captured.str() << "\"";
}

TEST(Surface, ModeThatIsNoSurfaceIsRefusedByName) {
  DisplayConfig d;
  d.mode = DisplayMode::kOpenXr;
  auto s = openSurface(d);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("display.mode = \"openxr\""), std::string::npos)
      << s.error().message;
}

TEST(LensModel, LensTableIsLensRayWithTheAberrationFactoredOut) {
  // Sizes that are no multiple of anything, so a row or eye offset error shows.
  HmdProfile p = withResolution(dk2Profile(), 162, 37);
  const auto s = setupOrDie(p, smallCalibration(), rotated());
  std::vector<float> table;
  buildLensTangentTable(s, table);
  ASSERT_EQ(table.size(), 2u * 162 * 37);
  for (int y = 0; y < 37; y += 6)
    for (int x = 0; x < 162; x += 5) {
      const int eye = x >= s.eyes[1].lens.viewport_x0_px ? 1 : 0;
      const EyeLens& lens = s.eyes[static_cast<std::size_t>(eye)].lens;
      const std::size_t i = 2 * (static_cast<std::size_t>(y) * 162 + static_cast<std::size_t>(x));
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector2d want = lensRay(lens, Eigen::Vector2d(x - lens.viewport_x0_px, y), c);
        const double a = lens.aberration[static_cast<std::size_t>(c)];
        EXPECT_NEAR(a * table[i], want.x(), 1e-6 * (1 + std::abs(want.x()))) << x << "," << y;
        EXPECT_NEAR(a * table[i + 1], want.y(), 1e-6 * (1 + std::abs(want.y()))) << x << "," << y;
      }
    }
}

TEST(LensModel, LensMeshCoversEachEyeWithLensRaysAtItsVertices) {
  // Sizes no cell divides.
  const HmdProfile p = withResolution(dk2Profile(), 162, 37);
  const auto s = setupOrDie(p, smallCalibration(), rotated());
  int covered_w = 0;
  for (int e = 0; e < 2; ++e) {
    LensMesh mesh;
    buildLensMesh(s, e, 8, mesh);
    EXPECT_EQ(mesh.viewport_x0_px, covered_w);
    covered_w += mesh.viewport_w_px;
    EXPECT_EQ(mesh.viewport_h_px, 37);
    // Grid lines every 8 pixels and on the far edges: 0, 8, .., w.
    const std::size_t nx = static_cast<std::size_t>((mesh.viewport_w_px + 7) / 8 + 1);
    const std::size_t ny = static_cast<std::size_t>((37 + 7) / 8 + 1);
    ASSERT_EQ(mesh.vertices.size(), nx * ny);
    EXPECT_EQ(mesh.indices.size(), 6 * (nx - 1) * (ny - 1));
    EXPECT_EQ(mesh.vertices.back().viewport_x_px, static_cast<float>(mesh.viewport_w_px));
    EXPECT_EQ(mesh.vertices.back().viewport_y_px, 37.0f);
    for (const std::uint32_t i : mesh.indices) EXPECT_LT(i, mesh.vertices.size());
    const EyeLens& lens = s.eyes[static_cast<std::size_t>(e)].lens;
    for (const LensMeshVertex& v : mesh.vertices) {
      // Window (y up, centres at +0.5) -> viewport pixel (y down, centres at integers).
      const Eigen::Vector2d want =
          lensRay(lens, Eigen::Vector2d(v.viewport_x_px - 0.5, 37 - v.viewport_y_px - 0.5), 1) /
          lens.aberration[1];
      EXPECT_NEAR(v.tangent_x, want.x(), 1e-6 * (1 + std::abs(want.x())));
      EXPECT_NEAR(v.tangent_y, want.y(), 1e-6 * (1 + std::abs(want.y())));
    }
  }
  EXPECT_EQ(covered_w, 162);
}

TEST(LensModel, LensMeshIsRefinedWhereTheMappingBends) {
  const auto calib = core::approximateOvrvisionCalibration();
  const auto full = setupOrDie(dk2Profile(), calib, rotated());
  // The headset's screen keeps the coarsest cell; the same lens on a small screen, or a tighter
  // tolerance, halves it; a tolerance nothing meets falls back to one cell per pixel.
  EXPECT_EQ(lensMeshCellPx(full, 16, 0.06), 16);
  EXPECT_EQ(lensMeshCellPx(full, 16, 0.02), 8);
  EXPECT_EQ(lensMeshCellPx(
                setupOrDie(withResolution(dk2Profile(), 320, 180), smallCalibration(), rotated()),
                16, 0.06),
            4);
  EXPECT_EQ(lensMeshCellPx(full, 16, 1e-9), 1);
  // A flat screen and a pinhole camera map linearly: any cell is exact.
  const OneToOne o = oneToOne(40, 30);
  EXPECT_EQ(lensMeshCellPx(setupOrDie(o.profile, o.calibration), 16, 1e-6), 16);
}

TEST(Shaders, FilesAndEmbeddedCopyAgree) {
  ASSERT_GE(kEmbeddedShaders.size(), 3u);
  for (const auto& e : kEmbeddedShaders) {
    auto file = loadShaderSource(e.name, sourceShaderDirectory());
    ASSERT_TRUE(file.ok()) << file.error().message;
    EXPECT_EQ(file->text, e.text) << e.name;
  }
  auto missing = loadShaderSource("distortion.frag", "/nonexistent/shaders");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/shaders/distortion.frag"),
            std::string::npos);
}

// ---- GPU: real GL through EGL ----

class Gpu : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto ctx = HeadlessContext::create();
    ASSERT_TRUE(ctx.ok()) << ctx.error().message;
    context_ = std::move(*ctx);
  }
  static void TearDownTestSuite() { context_.reset(); }
  void SetUp() override { ASSERT_TRUE(context_) << "no EGL context"; }

  // Renders `frame` through the GPU path; returns the read-back image.
  static RgbImage renderGpu(const DistortionSetup& s, const core::StereoFrame& frame,
                            const GpuRendererOptions& options = {}) {
    RgbImage out;
    auto r = DistortionRenderer::create(s, frame.format, options);
    EXPECT_TRUE(r.ok()) << r.error().message;
    if (!r.ok()) return out;
    auto target = OffscreenTarget::create(s.display_w_px, s.display_h_px);
    EXPECT_TRUE(target.ok());
    (*target)->bind();
    EXPECT_TRUE((*r)->upload(frame).ok());
    (*r)->draw();
    (*target)->readBack(out);
    return out;
  }
  static double gpuVsCpuPsnr(const HmdProfile& p, const ViewOptions& v,
                             const core::StereoFrame& frame) {
    const auto s = setupOrDie(p, smallCalibration(), v);
    RgbImage cpu;
    EXPECT_TRUE(renderReference(s, frame, cpu).ok());
    const RgbImage gpu = renderGpu(s, frame);
    auto psnr = psnrDb(gpu, cpu);
    EXPECT_TRUE(psnr.ok());
    if (psnr.ok()) std::printf("  GPU vs CPU (%s): %.1f dB\n", p.name.c_str(), *psnr);
    return psnr.ok() ? *psnr : 0;
  }

  static std::unique_ptr<HeadlessContext> context_;
};
std::unique_ptr<HeadlessContext> Gpu::context_;

TEST_F(Gpu, ContextIsGl33OrNewer) {
  EXPECT_NE(context_->description().find("GL"), std::string::npos);
}

TEST_F(Gpu, Dk2MatchesCpuReference) {
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(dk2Profile(), 320, 180), {}, frame), 40.0);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(dk2Profile(), 320, 180), rotated(), frame), 40.0);
}

TEST_F(Gpu, FlatMatchesCpuReference) {
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(flatProfile(), 320, 180), {}, frame), 40.0);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(flatProfile(), 320, 180), rotated(), frame), 40.0);
}

TEST_F(Gpu, RecordedStyleFramesMatchCpuReference) {
  const auto frame = recordedStyleFrame(320, 120);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(dk2Profile(), 320, 180), rotated(), frame), 40.0);
  EXPECT_GE(gpuVsCpuPsnr(withResolution(flatProfile(), 320, 180), {}, frame), 40.0);
}

TEST_F(Gpu, EveryInputFormatMatchesCpuReference) {
  for (auto fmt : {core::PixelFormat::kRgb8, core::PixelFormat::kBgra8, core::PixelFormat::kGray8,
                   core::PixelFormat::kYuyv}) {
    const auto frame = syntheticFrame(320, 120, fmt);
    EXPECT_GE(gpuVsCpuPsnr(withResolution(dk2Profile(), 320, 180), rotated(), frame), 40.0)
        << core::pixelFormatName(fmt);
  }
}

TEST_F(Gpu, RadialTangentialCameraMatchesCpuReference) {
  auto calib = smallCalibration();
  for (auto* eye : {&calib.left, &calib.right}) {
    eye->intrinsics.model = core::DistortionModel::kRadialTangential;
    eye->intrinsics.distortion = {-0.28, 0.09, 0.0012, -0.0007, -0.012, 0, 0, 0};
  }
  calib.right.R_rect_cam = viewRotationFromYawPitchRollDeg(1, 0.5, 0);
  const auto s = setupOrDie(withResolution(dk2Profile(), 320, 180), calib, rotated());
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  RgbImage cpu;
  ASSERT_TRUE(renderReference(s, frame, cpu).ok());
  auto psnr = psnrDb(renderGpu(s, frame), cpu);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GE(*psnr, 40.0);
}

TEST_F(Gpu, IdentityMappingReproducesTheFrame) {
  const OneToOne o = oneToOne(40, 30);
  ViewOptions v;
  v.edge_fade_px = 0;
  const auto s = setupOrDie(o.profile, o.calibration, v);
  const auto frame = syntheticFrame(80, 30, core::PixelFormat::kRgb8);
  const RgbImage gpu = renderGpu(s, frame);
  EXPECT_EQ(gpu.rgb, frame.pixels);
}

TEST_F(Gpu, ShaderErrorsNameTheFileAndCarryTheDriverLog) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("periscope_shaders_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(sourceShaderDirectory() / "fullscreen.vert", dir / "fullscreen.vert",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(sourceShaderDirectory() / "distortion_mesh.vert",
                             dir / "distortion_mesh.vert",
                             std::filesystem::copy_options::overwrite_existing);
  const auto s = setupOrDie(withResolution(dk2Profile(), 64, 36), smallCalibration());
  // The lens table's fragment shader, and the mesh's.
  for (const auto& [file, mesh_cell_px] :
       {std::pair{"distortion.frag", 0}, std::pair{"distortion_mesh.frag", 16}}) {
    std::ofstream(dir / file) << "#version 330 core\nvoid main() { undefined_call(); }\n";
    GpuRendererOptions options;
    options.shader_dir = dir;
    options.mesh_cell_px = mesh_cell_px;
    auto r = DistortionRenderer::create(s, core::PixelFormat::kBgr8, options);
    ASSERT_FALSE(r.ok());
    const std::string& m = r.error().message;
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find((dir / file).string()), std::string::npos) << m;
    EXPECT_NE(m.find("undefined_call"), std::string::npos) << m;  // the driver's log
  }
  std::filesystem::remove_all(dir);
}

TEST_F(Gpu, ShadersLoadFromTheSourceDirectory) {
  const auto s = setupOrDie(withResolution(dk2Profile(), 64, 36), smallCalibration());
  GpuRendererOptions options;
  options.shader_dir = sourceShaderDirectory();
  EXPECT_TRUE(DistortionRenderer::create(s, core::PixelFormat::kBgr8, options).ok());
}

TEST_F(Gpu, RetunedMappingFollowsTheCpuReference) {
  const auto calib = smallCalibration();
  const HmdProfile p = withResolution(dk2Profile(), 160, 90);
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  auto s = setupOrDie(p, calib);
  auto r = DistortionRenderer::create(s, frame.format, {});
  ASSERT_TRUE(r.ok());
  LensTuning t = tuningFrom(p, {});
  for (int i = 0; i < 6; ++i) applyTuningKey(t, TuningKey::kSeparationUp);
  applyTuningKey(t, TuningKey::kWarpDown);
  ViewOptions v;
  v.alignment_deg = {1.0, -1.0};
  const auto retuned = setupOrDie(tunedProfile(p, t), calib, v);
  ASSERT_TRUE((*r)->setMapping(retuned).ok());
  auto target = OffscreenTarget::create(160, 90);
  ASSERT_TRUE(target.ok());
  (*target)->bind();
  ASSERT_TRUE((*r)->upload(frame).ok());
  (*r)->draw();
  RgbImage gpu, cpu, old_cpu;
  (*target)->readBack(gpu);
  ASSERT_TRUE(renderReference(retuned, frame, cpu).ok());
  ASSERT_TRUE(renderReference(s, frame, old_cpu).ok());
  EXPECT_GE(*psnrDb(gpu, cpu), 40.0);
  EXPECT_LT(*psnrDb(gpu, old_cpu), 35.0);  // the re-tune really changed the picture
  EXPECT_FALSE((*r)->setMapping(setupOrDie(withResolution(dk2Profile(), 64, 36), calib)).ok());
}

TEST_F(Gpu, UploadRejectsAFrameOfTheWrongSize) {
  const auto s = setupOrDie(withResolution(dk2Profile(), 64, 36), smallCalibration());
  auto r = DistortionRenderer::create(s, core::PixelFormat::kBgr8, {});
  ASSERT_TRUE(r.ok());
  core::StereoFrame f;
  f.resize(1280, 480, core::PixelFormat::kBgr8);
  auto st = (*r)->upload(f);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("1280x480"), std::string::npos);
}

TEST_F(Gpu, RotationUpdatesFollowTheCpuReference) {
  // The reprojection path: one renderer, rotations replaced per frame.
  const auto calib = smallCalibration();
  auto s = setupOrDie(withResolution(dk2Profile(), 160, 90), calib);
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  auto r = DistortionRenderer::create(s, frame.format, {});
  ASSERT_TRUE(r.ok());
  auto target = OffscreenTarget::create(s.display_w_px, s.display_h_px);
  ASSERT_TRUE(target.ok());
  (*target)->bind();
  RgbImage gpu, cpu;
  for (int i = 0; i < 12; ++i) {
    ViewOptions v;
    v.delta_R[0] = v.delta_R[1] = viewRotationFromYawPitchRollDeg(2.0 * i, -1.0 * i, 0);
    updateViewRotation(s, calib, v);
    (*r)->setEyeRotations(s.eyes[0].R_cam_eye, s.eyes[1].R_cam_eye);
    ASSERT_TRUE((*r)->upload(frame).ok());
    (*r)->draw();
    (*target)->readBack(gpu);
    ASSERT_TRUE(renderReference(s, frame, cpu).ok());
    EXPECT_GE(*psnrDb(gpu, cpu), 40.0) << i;
    EXPECT_EQ((*r)->timing().display_index, i);
    EXPECT_GE((*r)->timing().upload_ms, 0.0);
  }
  // Timer queries come back without stalling: by now earlier frames' results have arrived.
  EXPECT_GE((*r)->timing().gpu_display_index, 0);
  EXPECT_GT((*r)->timing().gpu_ms, 0.0);
}

TEST_F(Gpu, LensTableAndDirectPathsBothHoldFiftyDbAgainstTheReference) {
  // The reference is the definition; both shaders must follow it on a profile, frames and
  // rotations neither was tuned on (the recorded-style frame, a display of no round size).
  const auto calib = smallCalibration();
  for (const HmdProfile& p :
       {withResolution(dk2Profile(), 320, 180), withResolution(dk2Profile(), 242, 131)}) {
    const auto s = setupOrDie(p, calib, rotated());
    for (const auto& frame :
         {syntheticFrame(320, 120, core::PixelFormat::kBgr8), recordedStyleFrame(320, 120)}) {
      RgbImage cpu;
      ASSERT_TRUE(renderReference(s, frame, cpu).ok());
      for (const auto& [lens_table, mesh_cell_px] :
           {std::pair{true, 0}, std::pair{false, 0}, std::pair{true, 4}, std::pair{true, 8},
            std::pair{true, 16}}) {
        GpuRendererOptions o;
        o.lens_table = lens_table;
        o.mesh_cell_px = mesh_cell_px;
        auto psnr = psnrDb(renderGpu(s, frame, o), cpu);
        ASSERT_TRUE(psnr.ok());
        std::printf("  %dx%d lens_table %d mesh_cell_px %d: %.1f dB\n", p.h_resolution_px,
                    p.v_resolution_px, lens_table, mesh_cell_px, *psnr);
        if (mesh_cell_px > 0)
          std::printf("    cell %d\n", lensMeshCellPx(s, mesh_cell_px, o.mesh_tolerance_px));
        EXPECT_GE(*psnr, 50.0) << "lens_table " << lens_table << " mesh_cell_px " << mesh_cell_px;
      }
    }
  }
}

TEST_F(Gpu, EveryPathHoldsFiftyDbAtTheHeadsetsFullSize) {
  // The mesh is tuned on the small displays above; judge it where it runs: the DK2's screen, the
  // default camera model at the Ovrvision's size, a rotated view, a frame it was not tuned on.
  const auto s = setupOrDie(dk2Profile(), core::approximateOvrvisionCalibration(), rotated());
  for (const auto& frame :
       {recordedStyleFrame(1280, 480), syntheticFrame(1280, 480, core::PixelFormat::kBgr8)}) {
    RgbImage cpu;
    ASSERT_TRUE(renderReference(s, frame, cpu).ok());
    for (const int mesh_cell_px : {GpuRendererOptions{}.mesh_cell_px, 0}) {
      GpuRendererOptions o;
      o.mesh_cell_px = mesh_cell_px;
      auto psnr = psnrDb(renderGpu(s, frame, o), cpu);
      ASSERT_TRUE(psnr.ok());
      std::printf("  1920x1080 mesh_cell_px %d (cell %d): %.1f dB\n", mesh_cell_px,
                  mesh_cell_px ? lensMeshCellPx(s, mesh_cell_px, o.mesh_tolerance_px) : 0, *psnr);
      EXPECT_GE(*psnr, 50.0) << "mesh_cell_px " << mesh_cell_px;
    }
  }
}

TEST_F(Gpu, ACameraModelChangeOnRetuneRecompilesThatEye) {
  // The lens-table shader has the camera model compiled in; a new calibration must not keep
  // drawing with the old one.
  auto calib = smallCalibration();
  const HmdProfile p = withResolution(dk2Profile(), 160, 90);
  const auto frame = syntheticFrame(320, 120, core::PixelFormat::kBgr8);
  auto r = DistortionRenderer::create(setupOrDie(p, calib), frame.format, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  calib.right.intrinsics.model = core::DistortionModel::kRadialTangential;
  calib.right.intrinsics.distortion = {-0.28, 0.09, 0.0012, -0.0007, -0.012, 0, 0, 0};
  const auto s = setupOrDie(p, calib, rotated());
  ASSERT_TRUE((*r)->setMapping(s).ok());
  auto target = OffscreenTarget::create(160, 90);
  ASSERT_TRUE(target.ok());
  (*target)->bind();
  (*r)->setEyeRotations(s.eyes[0].R_cam_eye, s.eyes[1].R_cam_eye);
  ASSERT_TRUE((*r)->upload(frame).ok());
  (*r)->draw();
  RgbImage gpu, cpu;
  (*target)->readBack(gpu);
  ASSERT_TRUE(renderReference(s, frame, cpu).ok());
  EXPECT_GE(*psnrDb(gpu, cpu), 50.0);
}

}  // namespace
}  // namespace periscope::renderer
