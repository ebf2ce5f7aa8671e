// tests/test_openxr.cpp — the OpenXR display: eye geometry and layer poses (pure), the openxr
// pose source's slot, a missing runtime, and — with a runtime (XR_RUNTIME_JSON; CI builds
// Monado's null compositor) — the session life-cycle, submitted frames, swapchain read-back and
// `periscope run --display openxr` end to end.
#include <GL/glew.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "app/app_config.h"
#include "app/run/run_session.h"
#include "capture/frame_code.h"
#include "renderer/headless_context.h"
#include "renderer/lens_model.h"
#include "renderer/openxr/xr_display.h"
#include "renderer/openxr/xr_eye_mapping.h"
#include "robotlink/pose_source.h"
#include "test_support.h"

namespace periscope {
namespace {

// The configured test runtime (XR_RUNTIME_JSON wins), on Monado's display-less compositor.
const bool kRuntimeEnvironment = [] {
  ::setenv("XRT_COMPOSITOR_NULL", "1", 0);
  if (*PERISCOPE_TEST_XR_RUNTIME_JSON)
    ::setenv("XR_RUNTIME_JSON", PERISCOPE_TEST_XR_RUNTIME_JSON, 0);
  return true;
}();

using renderer::XrEyeView;

XrEyeView eyeView(double l_deg, double r_deg, double u_deg, double d_deg) {
  XrEyeView v;
  v.angle_left_rad = core::degToRad(l_deg);
  v.angle_right_rad = core::degToRad(r_deg);
  v.angle_up_rad = core::degToRad(u_deg);
  v.angle_down_rad = core::degToRad(d_deg);
  return v;
}

TEST(OpenXrEyeMapping, LensFreeEyePixelsSpanTheViewsFieldOfView) {
  const XrEyeView v = eyeView(-50, 40, 45, -55);  // asymmetric, as real headsets are
  const int w = 200, h = 180;
  const renderer::EyeLens lens = renderer::undistortedEyeLens(v, 1, w, h);
  EXPECT_EQ(lens.viewport_x0_px, w);
  // The outer edges of the corner pixels (pixel centres at integers, edges at -0.5 and w-0.5).
  const Eigen::Vector2d top_left = renderer::lensRay(lens, {-0.5, -0.5}, 1);
  const Eigen::Vector2d bottom_right = renderer::lensRay(lens, {w - 0.5, h - 0.5}, 1);
  EXPECT_NEAR(top_left.x(), std::tan(v.angle_left_rad), 1e-12);
  EXPECT_NEAR(top_left.y(), -std::tan(v.angle_up_rad), 1e-12) << "y is down: the top looks up";
  EXPECT_NEAR(bottom_right.x(), std::tan(v.angle_right_rad), 1e-12);
  EXPECT_NEAR(bottom_right.y(), -std::tan(v.angle_down_rad), 1e-12);
  // No chromatic spread: the runtime corrects the lens.
  const Eigen::Vector2d p(37, 101);
  EXPECT_LT((renderer::lensRay(lens, p, 0) - renderer::lensRay(lens, p, 2)).norm(), 1e-15);
}

TEST(OpenXrEyeMapping, OpticalRotationIsTheSameTurnInTheFlippedAxes) {
  const Eigen::Matrix3d F = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, -0.4).normalized()).toRotationMatrix();
  const Eigen::Vector3d v(0.3, -0.2, 0.9);
  EXPECT_LT((renderer::opticalFromXr(R) * (F * v) - F * (R * v)).norm(), 1e-12);
  // Turning left in OpenXR (about +y, looking along -z) is a turn towards -x in the optical
  // frame as well: the forward ray ends up on the left.
  const Eigen::Matrix3d left = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LT((renderer::opticalFromXr(left) * Eigen::Vector3d::UnitZ()).x(), -0.1);
}

// The capture-pose layer must tell the runtime exactly the view the reprojected path draws:
// a direction seen in the desired eye at ray d is, in the captured view the layer names, at
// delta_R * d (optical frame), for any eye pose and any correction.
TEST(OpenXrEyeMapping, CapturePoseLayerNamesTheViewTheCameraHad) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d F = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (int i = 0; i < 50; ++i) {
    XrEyeView eye = eyeView(-45, 45, 45, -45);
    eye.pose.orientation = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d delta =
        Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    const XrEyeView cap = renderer::capturePoseView(eye, delta);
    const Eigen::Vector3d d_opt = Eigen::Vector3d(u(rng), u(rng), 1).normalized();
    const Eigen::Vector3d world = eye.pose.orientation * (F * d_opt);  // reference space
    const Eigen::Vector3d in_captured_opt = F * (cap.pose.orientation.conjugate() * world);
    EXPECT_LT((in_captured_opt - delta * d_opt).norm(), 1e-9);
    EXPECT_EQ(cap.angle_left_rad, eye.angle_left_rad);
  }
}

class FakeLocator final : public robotlink::HeadLocator {
 public:
  std::optional<core::Pose> locateHead(core::TimestampNs t_ns) const override {
    if (!tracking) return std::nullopt;
    core::Pose p;
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()));
    p.time_ns = t_ns;
    return p;
  }
  bool tracking = true;
};

TEST(OpenXrPoseSource, ReadsTheAttachedHeadAndGoesStaleWithoutIt) {
  auto slot = std::make_shared<robotlink::HeadLocatorSlot>();
  robotlink::PoseConfig pc;
  pc.source = "openxr";
  auto src = robotlink::openPoseSource(pc, nullptr, slot);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_FALSE((*src)->latest()) << "no sample before the session exists";
  FakeLocator loc;
  slot->attach(&loc);
  const core::TimestampNs before = core::Clock::nowNs();
  auto p = (*src)->latest();
  ASSERT_TRUE(p);
  EXPECT_GE(p->time_ns, before) << "stamped with the time it was located at";
  EXPECT_NEAR(core::angularDistanceRad(p->orientation, Eigen::Quaterniond::Identity()), 0.1, 1e-9);
  // Tracking lost, then the session gone: the old sample with its old time (the watchdog's cue).
  loc.tracking = false;
  auto lost = (*src)->latest();
  ASSERT_TRUE(lost);
  EXPECT_EQ(lost->time_ns, p->time_ns);
  slot->detach();
  EXPECT_EQ((*src)->latest()->time_ns, p->time_ns);
}

TEST(OpenXrPoseSource, NeedsTheOpenXrDisplay) {
  robotlink::PoseConfig pc;
  pc.source = "openxr";
  auto src = robotlink::openPoseSource(pc);
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("display.mode = \"openxr\""), std::string::npos)
      << src.error().message;
}

// Environment for one test; restores the previous value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

std::filesystem::path freshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("periscope_test_openxr_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// No runtime (a manifest that does not exist, or one naming a library that does not): a
// non-zero exit and one line with the loader's reason, never a crash.
TEST(OpenXrRuntimeMissing, RunExitsWithTheLoadersReason) {
  const auto dir = freshDir("missing");
  const auto manifest = dir / "broken_runtime.json";
  std::ofstream(manifest) << R"({"file_format_version": "1.0.0", "runtime": )"
                          << R"({"library_path": "./no_such_runtime.so"}})";
  for (const std::string& json : {(dir / "absent.json").string(), manifest.string()}) {
    // XDG_CONFIG_DIRS and HOME elsewhere: no installed active runtime to fall back on.
    const auto r = test::runCommand("XR_RUNTIME_JSON=" + json + " XDG_CONFIG_DIRS=" + dir.string() +
                                    " XDG_CONFIG_HOME=" + dir.string() + " " + PERISCOPE_EXE +
                                    " --set telemetry.enabled=false run --display openxr "
                                    "--headless --seconds 2 --no-audio");
    const std::string& out = r.out;
    EXPECT_GT(r.exit_code, 0) << "exit " << r.exit_code << ": " << out;
    EXPECT_NE(out.find("OpenXR xrEnumerateInstanceExtensionProperties failed: XR_ERROR_RUNTIME_"),
              std::string::npos)
        << out;
  }
}

// ---- With a runtime (Monado's null compositor in CI) ----

bool haveRuntime() {
  const char* json = std::getenv("XR_RUNTIME_JSON");
  return json && std::filesystem::exists(json);
}

#define REQUIRE_RUNTIME()                                                                \
  if (!haveRuntime())                                                                    \
  GTEST_SKIP() << "no OpenXR runtime: set XR_RUNTIME_JSON (scripts in docs/openxr.md); " \
                  "CI builds Monado's null compositor"

TEST(OpenXrDisplay, SessionRunsFramesAndTheSwapchainHoldsWhatWasDrawn) {
  REQUIRE_RUNTIME();
  auto gl = renderer::HeadlessContext::create();
  ASSERT_TRUE(gl.ok()) << gl.error().message;
  renderer::XrDisplayOptions o;
  o.resolution_scale = 0.25;
  auto made = renderer::XrDisplay::create(o, **gl);
  ASSERT_TRUE(made.ok()) << made.error().message;
  renderer::XrDisplay& xr = **made;
  EXPECT_GE(xr.eyeWidthPx(), 16);

  // The pose loop's view of the head, from another thread, while frames run.
  std::atomic<bool> stop{false};
  std::atomic<int> poses{0};
  std::thread poser([&] {
    while (!stop) {
      if (xr.locateHead(core::Clock::nowNs())) ++poses;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  int rendered = 0, failed = 0, checked = 0;
  const core::TimestampNs end_ns = core::Clock::nowNs() + 3 * core::kNsPerS;
  core::TimestampNs last_display_ns = 0;
  while (core::Clock::nowNs() < end_ns) {
    ASSERT_TRUE(xr.pollEvents().ok());
    if (!xr.running()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    renderer::XrFrame f;
    ASSERT_TRUE(xr.beginFrame(f).ok());
    EXPECT_GT(f.predicted_display_ns, last_display_ns) << "display times go forward";
    last_display_ns = f.predicted_display_ns;
    if (f.should_render) {
      ++rendered;
      // Left eye red, right eye green (GL origin bottom-left, left half = left eye).
      glEnable(GL_SCISSOR_TEST);
      glScissor(0, 0, xr.eyeWidthPx(), xr.eyeHeightPx());
      glClearColor(1, 0, 0, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      glScissor(xr.eyeWidthPx(), 0, xr.eyeWidthPx(), xr.eyeHeightPx());
      glClearColor(0, 1, 0, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      glDisable(GL_SCISSOR_TEST);
      if (rendered % 10 == 1) {
        renderer::RgbImage left, right;
        xr.readBackEye(0, left);
        xr.readBackEye(1, right);
        ASSERT_EQ(left.width_px, xr.eyeWidthPx());
        EXPECT_EQ(left.at(3, 3)[0], 255);
        EXPECT_EQ(left.at(3, 3)[1], 0);
        EXPECT_EQ(right.at(3, 3)[0], 0);
        EXPECT_EQ(right.at(3, 3)[1], 255);
        ++checked;
      }
    }
    core::TimestampNs submit_ns = 0;
    if (!xr.endFrame(f, f.eyes, submit_ns).ok()) ++failed;
  }
  stop = true;
  poser.join();
  const auto& n = xr.counts();
  EXPECT_GE(static_cast<int>(xr.furthestPhase()), static_cast<int>(renderer::XrPhase::kVisible))
      << "furthest: " << renderer::xrPhaseName(xr.furthestPhase());
  EXPECT_GT(n.frames_begun, 20u);
  EXPECT_GE(n.frames_submitted * 10, n.frames_begun * 9) << "fewer than 90 % submitted";
  EXPECT_EQ(failed, 0);
  EXPECT_GT(checked, 0);
  EXPECT_EQ(n.views_located, n.frames_rendered) << "views every rendered frame";
  EXPECT_GT(poses.load(), 100) << "the pose thread located the head";
  // The operator quits: the exit request runs through STOPPING (xrEndSession) to EXITING while
  // the frame loop keeps turning.
  xr.requestExit();
  const core::TimestampNs give_up_ns = core::Clock::nowNs() + 3 * core::kNsPerS;
  while (!xr.exitRequested() && core::Clock::nowNs() < give_up_ns) {
    ASSERT_TRUE(xr.pollEvents().ok());
    if (!xr.running()) continue;
    renderer::XrFrame f;
    ASSERT_TRUE(xr.beginFrame(f).ok());
    core::TimestampNs submit_ns = 0;
    f.should_render = false;
    ASSERT_TRUE(xr.endFrame(f, f.eyes, submit_ns).ok());
  }
  EXPECT_TRUE(xr.exitRequested()) << "no EXITING after the exit request; in "
                                  << renderer::xrPhaseName(xr.phase());
  EXPECT_FALSE(xr.running());
  EXPECT_FALSE(xr.locateHead(core::Clock::nowNs())) << "no head once the session stopped";
  made->reset();
}

std::vector<std::vector<double>> readCsv(const std::filesystem::path& file,
                                         std::vector<std::string>& header) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::vector<double>> rows;
  bool first = true;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) {
      if (first) {
        header.push_back(cell);
      } else {
        row.push_back(std::strtod(cell.c_str(), nullptr));
      }
    }
    if (!first) rows.push_back(row);
    first = false;
  }
  return rows;
}

std::size_t col(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// For a look at what the eye showed when a check fails.
void writePpm(const std::filesystem::path& file, const renderer::RgbImage& img) {
  std::ofstream f(file, std::ios::binary);
  f << "P6\n" << img.width_px << " " << img.height_px << "\n255\n";
  f.write(reinterpret_cast<const char*>(img.rgb.data()),
          static_cast<std::streamsize>(img.rgb.size()));
}

app::AppConfig openXrConfig(const std::filesystem::path& dir, std::vector<std::string> extra) {
  std::vector<std::string> o = {"display.mode=openxr", "display.openxr_resolution_scale=4",
                                "audio.enabled=false",
                                "telemetry.directory=\"" + dir.string() + "\"", "run.seconds=4"};
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = app::loadAppConfig(std::nullopt, o);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? loaded->config : app::AppConfig{};
}

// The whole loop on the runtime, head from the runtime, arm engaged: frames submitted, the
// swapchain shows the capture telemetry names. (The hold at exit is the run's common shutdown,
// RobotLoop's destructor, which test_run checks.)
TEST(OpenXrRun, EngagedRunSubmitsFramesShowingTheNamedCapture) {
  REQUIRE_RUNTIME();
  const auto dir = freshDir("e2e");
  app::AppConfig cfg =
      openXrConfig(dir, {"pose.source=openxr", "run.engage_at_start=true", "run.seconds=5"});
  app::run::RunHooks hooks;
  hooks.readback_every = 3;
  int readbacks = 0, decoded = 0, mismatches = 0;
  std::int64_t frames = 0, failed = 0, with_pose = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const app::run::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    if (++readbacks == 3) writePpm(dir / "left_eye.ppm", img);
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      if (found.code.capture_ns != rec.capture_ns) ++mismatches;
    }
  };
  hooks.on_frame = [&](const app::run::FrameRecord& rec, app::run::RunControl&) {
    ++frames;
    if (rec.missed_vsync) ++failed;
    if (rec.pose_sample_ns != 0) ++with_pose;
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(frames, 10) << "frames are paced by the runtime; a loaded machine makes fewer";
  EXPECT_LE(failed * 10, frames) << "more than 10 % of xrEndFrame calls failed";
  EXPECT_GE(with_pose * 10, frames * 9) << "a head pose behind fewer than 90 % of frames";
  EXPECT_GT(summary->targets_sent, 10u) << "the engaged arm followed the runtime's head";
  EXPECT_GT(readbacks, 2);
  EXPECT_GT(decoded, 0) << "no frame code in the left eye's swapchain image";
  EXPECT_EQ(mismatches, 0) << "the swapchain showed another capture than telemetry names";

  // frames.csv: the runtime's display times go forward and every frame has its submit time.
  std::vector<std::string> h;
  const auto rows = readCsv(dir / "frames.csv", h);
  ASSERT_GT(rows.size(), 10u);
  const std::size_t pd = col(h, "predicted_display_ns"), sw = col(h, "swap_ns");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GT(rows[i][pd], rows[i - 1][pd]);
    EXPECT_GT(rows[i][sw], 0);
  }
}

// An injected head rotation turns the view: a yaw from a pose log (the arm held, so the camera
// stays put) moves the frame code in the eye image to the right, as a left turn must.
TEST(OpenXrRun, InjectedHeadYawTurnsTheEyeView) {
  REQUIRE_RUNTIME();
  const auto dir = freshDir("yaw");
  const auto log = dir / "head.txt";
  {
    // 0 deg for 1.5 s, then 6 deg to the left (about HMD +y), held; thesis format (q1 = w).
    std::ofstream f(log);
    const double half = core::degToRad(6.0) / 2;
    for (int i = 0; i <= 600; ++i) {
      const double t = i * 0.01;
      const bool turned = t >= 1.5;
      f << t << " 0 0 0 " << (turned ? std::cos(half) : 1.0) << " 0 "
        << (turned ? std::sin(half) : 0.0) << " 0\n";
    }
  }
  app::AppConfig cfg =
      openXrConfig(dir, {"pose.source=log", "pose.log_file=\"" + log.string() + "\"",
                         "run.seconds=3.5", "run.prediction=false"});
  app::run::RunHooks hooks;
  hooks.readback_every = 4;
  std::vector<double> before_x, after_x;
  double correction_after = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const app::run::FrameRecord& rec) {
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      if (rec.correction_deg < 0.5) before_x.push_back(found.center_x_px);
      if (rec.correction_deg > 5.5) {
        after_x.push_back(found.center_x_px);
        correction_after = rec.correction_deg;
      }
    }
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_FALSE(before_x.empty()) << "no frame code before the turn";
  ASSERT_FALSE(after_x.empty()) << "no frame code after the turn";
  EXPECT_NEAR(correction_after, 6.0, 0.5);
  // Turning left brings what was straight ahead to the right of the view (6 deg is tens of px).
  EXPECT_GT(after_x.back() - before_x.front(), 5.0)
      << "before " << before_x.front() << " px, after " << after_x.back() << " px";
}

}  // namespace
}  // namespace periscope
