// tests/test_openxr.cpp — the OpenXR display: eye geometry and layer poses (pure), the openxr
// pose source's slot, a missing runtime, and — with a runtime (XR_RUNTIME_JSON; CI builds
// Monado's null compositor) — the session life-cycle, submitted frames, swapchain read-back and
// `periscope run --display openxr` end to end.
#include <GL/glew.h>
#include <gtest/gtest.h>
#include <openxr/openxr.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "capture/frame_code.h"
#include "monado_remote.h"
#include "renderer/headless_context.h"
#include "renderer/hud_panel.h"
#include "renderer/lens_model.h"
#include "renderer/openxr/xr_actions.h"
#include "renderer/openxr/xr_result.h"
#include "renderer/xr_display.h"
#include "renderer/xr_eye_mapping.h"
#include "renderer/xr_hud_quad.h"
#include "test_support.h"
#include "tracking/pose_source.h"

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

// The HUD quad hangs below the line of sight, faces the eyes, spans the angle asked for, and
// its text is big enough to read: a glyph of the panel subtends about a degree (a 20/20 eye
// resolves letters of 5 arcmin; reading is comfortable from about 0.3 deg) at 20 px/deg.
TEST(OpenXrHudQuad, PlacementFacesTheEyesAndTheTextIsReadable) {
  const renderer::XrHudQuad q = renderer::hudQuadPlacement(30, 14, 10, 1.5);
  const Eigen::Vector3d c = q.pose_in_view.position_mm / 1000.0;
  EXPECT_NEAR(c.norm(), 1.5, 1e-9);
  EXPECT_NEAR(core::radToDeg(std::atan2(-c.y(), -c.z())), 10.0, 1e-9) << "10 deg below ahead";
  const Eigen::Vector3d normal = q.pose_in_view.orientation * Eigen::Vector3d::UnitZ();
  EXPECT_LT((normal + c.normalized()).norm(), 1e-9) << "the quad's face points at the eyes";
  EXPECT_NEAR(core::radToDeg(2 * std::atan(q.width_m / 2 / 1.5)), 30.0, 1e-9);
  EXPECT_NEAR(core::radToDeg(2 * std::atan(q.height_m / 2 / 1.5)), 14.0, 1e-9);

  const renderer::XrHudQuad d = renderer::defaultHudQuad();
  const double px_per_deg = renderer::kHudPanelHeightPx / renderer::kHudPanelHeightDeg;
  EXPECT_GE(px_per_deg, 18.0) << "the panel is sharper than the runtime can show";
  EXPECT_NEAR(d.width_m / d.height_m,
              double(renderer::kHudPanelWidthPx) / renderer::kHudPanelHeightPx, 0.05)
      << "square pixels";
  auto gl = renderer::HeadlessContext::create();
  ASSERT_TRUE(gl.ok()) << gl.error().message;
  (*gl)->makeCurrent();
  auto panel = renderer::HudPanel::create(renderer::kHudPanelWidthPx, renderer::kHudPanelHeightPx);
  ASSERT_TRUE(panel.ok()) << panel.error().message;
  const double glyph_deg = (*panel)->glyphHeightPx() / px_per_deg;
  EXPECT_GT(glyph_deg, 0.8);
  EXPECT_LT(glyph_deg, 2.0) << "and not so big that the status lines no longer fit";
}

class FakeLocator final : public tracking::HeadLocator {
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
  auto slot = std::make_shared<tracking::HeadLocatorSlot>();
  tracking::PoseConfig pc;
  pc.source = tracking::PoseSourceKind::kOpenXr;
  auto src = tracking::openPoseSource(pc, nullptr, slot);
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
  tracking::PoseConfig pc;
  pc.source = tracking::PoseSourceKind::kOpenXr;
  auto src = tracking::openPoseSource(pc);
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

#define REQUIRE_RUNTIME()                                                                        \
  if (!haveRuntime())                                                                            \
  GTEST_SKIP() << "no OpenXR runtime: this test needs one. Build Monado's null compositor "      \
                  "(docs/openxr.md, \"Testing on Monado\") and run with XR_RUNTIME_JSON set to " \
                  "its manifest, or configure the build with XR_RUNTIME_JSON set"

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
  std::vector<std::string> o = {"display.mode=openxr",
                                "display.openxr_resolution_scale=4",
                                "audio.enabled=false",
                                "telemetry.format=\"csv\"",
                                "telemetry.directory=\"" + dir.string() + "\"",
                                "run.seconds=4"};
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = app::loadAppConfig(std::nullopt, o);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? loaded->config : app::AppConfig{};
}

// The whole loop on the runtime, head from the runtime, arm engaged: frames submitted, the
// swapchain shows the capture telemetry names. (The hold at exit is the run's common shutdown,
// teleop::RobotLoop's destructor, which test_run checks.)
TEST(OpenXrRun, EngagedRunSubmitsFramesShowingTheNamedCapture) {
  REQUIRE_RUNTIME();
  const auto dir = freshDir("e2e");
  app::AppConfig cfg =
      openXrConfig(dir, {"pose.source=openxr", "run.engage_at_start=true", "run.seconds=5"});
  app::run::RunHooks hooks;
  hooks.readback_every = 3;
  int readbacks = 0, decoded = 0, mismatches = 0;
  std::int64_t frames = 0, failed = 0, with_pose = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    if (++readbacks == 3) writePpm(dir / "left_eye.ppm", img);
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      if (found.code.capture_ns != rec.capture_ns) ++mismatches;
    }
  };
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl&) {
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

// Seen with Debian's loader (1.0.20): a process that already made an instance without the API
// layer does not load it for a later one, so a test that needs it must make the first instance
// of its process (ctest runs each test on its own).
constexpr const char* kLayerNotLoaded =
    "the API layer did not load: this process made an OpenXR instance without it before; run "
    "this test on its own (ctest does, or --gtest_filter)";

// For the tests that need the API layer: unless this process runs exactly this one test (as
// ctest runs each), run it again alone in a child process and take its verdict, so that running
// the whole binary at once works too. True when the child ran it: the caller returns.
bool ranAloneInAChildProcess() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = std::string(info->test_suite_name()) + "." + info->name();
  if (::testing::GTEST_FLAG(filter) == name) return false;
  const std::string filter = "--gtest_filter=" + name;
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/proc/self/exe", "test_openxr", filter.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  EXPECT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << name << " failed in its own process (its output is above)";
  return true;
}

// One run with a 6 deg head yaw from a pose log (the arm held, so the camera stays put): where
// the frame code sits in the left eye's swapchain image before and after the turn, and — from
// the recording API layer between the loader and the runtime — the turn from the located left
// eye to the pose the projection layer was submitted with, on the first and last frames.
struct YawRun {
  std::vector<double> before_x, after_x;
  double correction_after = 0;
  std::vector<double> turn_first_deg, turn_last_deg, yaw_last_deg;
  double shift_px() const { return after_x.back() - before_x.front(); }
};

YawRun runWithInjectedYaw(const std::string& name, const std::string& layer_mode) {
  YawRun out;
  const auto dir = freshDir(name);
  const auto log = dir / "head.txt";
  {
    // 0 deg for 2.5 s (the runtime's start takes a while on a loaded machine), then 6 deg to
    // the left (about HMD +y), held; thesis format (q1 = w).
    std::ofstream f(log);
    const double half = core::degToRad(6.0) / 2;
    for (int i = 0; i <= 700; ++i) {
      const double t = i * 0.01;
      const bool turned = t >= 2.5;
      f << t << " 0 0 0 " << (turned ? std::cos(half) : 1.0) << " 0 "
        << (turned ? std::sin(half) : 0.0) << " 0\n";
    }
  }
  const ScopedEnv layer_path("XR_API_LAYER_PATH", PERISCOPE_TEST_XR_FAULT_LAYER_DIR);
  const ScopedEnv layer_on("XR_ENABLE_API_LAYERS", "XR_APILAYER_PERISCOPE_fault");
  const ScopedEnv frame_log("PERISCOPE_XR_FRAME_LOG", (dir / "frames_submitted.log").string());
  app::AppConfig cfg = openXrConfig(
      dir, {"pose.source=log", "pose.log_file=\"" + log.string() + "\"", "run.seconds=4.5",
            "run.prediction=false", "display.openxr_layer=" + layer_mode});
  app::run::RunHooks hooks;
  hooks.readback_every = 4;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      if (rec.correction_deg < 0.5) out.before_x.push_back(found.center_x_px);
      if (rec.correction_deg > 5.5) {
        out.after_x.push_back(found.center_x_px);
        out.correction_after = rec.correction_deg;
      }
    }
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  EXPECT_TRUE(summary.ok()) << summary.error().message;
  std::ifstream in(dir / "frames_submitted.log");
  EXPECT_TRUE(in) << kLayerNotLoaded;
  std::vector<std::pair<double, double>> layered;  // turn, yaw of frames with a layer
  long long ns = 0;
  int layers = 0, quads = 0;
  double turn = 0, yaw = 0;
  while (in >> ns >> layers >> quads >> turn >> yaw)
    if (layers > 0) layered.emplace_back(turn, yaw);
  for (std::size_t i = 0; i < layered.size(); ++i) {
    if (i < 5) out.turn_first_deg.push_back(layered[i].first);
    if (i + 5 >= layered.size()) {
      out.turn_last_deg.push_back(layered[i].first);
      out.yaw_last_deg.push_back(layered[i].second);
    }
  }
  return out;
}

// An injected head rotation turns the view: the frame code in the eye image moves to the right,
// as a left turn must, and the runtime is handed the view it located (nothing left to correct).
TEST(OpenXrRun, InjectedHeadYawTurnsTheEyeView) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  const YawRun r = runWithInjectedYaw("yaw", "reprojected");
  ASSERT_FALSE(r.before_x.empty()) << "no frame code before the turn";
  ASSERT_FALSE(r.after_x.empty()) << "no frame code after the turn";
  EXPECT_NEAR(r.correction_after, 6.0, 0.5);
  // Turning left brings what was straight ahead to the right of the view (6 deg is tens of px).
  EXPECT_GT(r.shift_px(), 5.0) << "before " << r.before_x.front() << " px, after "
                               << r.after_x.back() << " px";
  ASSERT_EQ(r.turn_last_deg.size(), 5u) << "the recording layer saw no frames";
  for (double t : r.turn_last_deg) EXPECT_LT(t, 0.05) << "the layer is not the located view";
  std::printf(
      "reprojected: frame code moved %.1f px for the 6 deg turn; layer vs located view "
      "%.3f deg\n",
      r.shift_px(), r.turn_last_deg.back());
}

// The alternative layer: the frame drawn as captured (the code stays where it was) and the
// layer's pose turned by the correction instead, so a runtime that reprojects rotation shows
// the same picture as the reprojected layer.
TEST(OpenXrRun, CapturePoseLayerHandsTheTurnToTheRuntime) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  const YawRun r = runWithInjectedYaw("yaw_capture", "capture_pose");
  ASSERT_FALSE(r.before_x.empty()) << "no frame code before the turn";
  ASSERT_FALSE(r.after_x.empty()) << "no frame code after the turn";
  EXPECT_NEAR(r.correction_after, 6.0, 0.5);
  EXPECT_LT(std::abs(r.shift_px()), 2.0) << "the image was rotated: before " << r.before_x.front()
                                         << " px, after " << r.after_x.back() << " px";
  ASSERT_EQ(r.turn_last_deg.size(), 5u) << "the recording layer saw no frames";
  for (double t : r.turn_first_deg) EXPECT_LT(t, 0.5) << "a turn before the head turned";
  for (std::size_t i = 0; i < r.turn_last_deg.size(); ++i) {
    EXPECT_NEAR(r.turn_last_deg[i], 6.0, 0.5) << "the layer's pose does not carry the turn";
    EXPECT_LT(r.yaw_last_deg[i], -5.5) << "not a yaw to the right (where the camera still looks)";
  }
  std::printf("capture_pose: frame code moved %.1f px; layer vs located view %.3f deg (yaw %.3f)\n",
              r.shift_px(), r.turn_last_deg.back(), r.yaw_last_deg.back());
}

// Every log line of the code under test, for what only the log says (counts at exit, states).
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4000)) {
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  std::string text() const {
    std::string all;
    for (const auto& l : sink_->last_formatted()) all += l;
    return all;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

// Rows of text in an image: bands of rows holding white glyph pixels, separated by at least
// 4 rows without any. Returns each band's height in px.
std::vector<int> textBands(const renderer::RgbImage& img) {
  std::vector<int> bands;
  int start = -1, last = -10;
  for (int y = 0; y < img.height_px; ++y) {
    int bright = 0;
    for (int x = 0; x < img.width_px; ++x) {
      const std::uint8_t* p = img.at(x, y);
      if (p[0] > 180 && p[1] > 180 && p[2] > 180) ++bright;
    }
    if (bright < 2) continue;
    if (y - last > 4) {
      if (start >= 0) bands.push_back(last - start + 1);
      start = y;
    }
    last = y;
  }
  if (start >= 0) bands.push_back(last - start + 1);
  return bands;
}

// The HUD in the headset: its panel image (read back from the HUD swapchain the runtime
// composites) holds the status text, one row of glyphs per line at a readable size, the text
// follows the run (the arm line changes when the arm engages), and every frame with the eyes'
// layer also submitted the quad.
TEST(OpenXrRun, HudPanelIsInItsSwapchainAndSubmittedAsAQuadLayer) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  const auto dir = freshDir("hud");
  app::AppConfig cfg = openXrConfig(dir, {"run.hud=true", "run.seconds=4"});
  const ScopedEnv layer_path("XR_API_LAYER_PATH", PERISCOPE_TEST_XR_FAULT_LAYER_DIR);
  const ScopedEnv layer_on("XR_ENABLE_API_LAYERS", "XR_APILAYER_PERISCOPE_fault");
  const ScopedEnv frame_log("PERISCOPE_XR_FRAME_LOG", (dir / "frames_submitted.log").string());
  app::run::RunHooks hooks;
  std::vector<renderer::RgbImage> panels;
  std::vector<bool> engaged_at;
  bool engage_sent = false;
  core::TimestampNs first_frame_ns = 0;
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl& c) {
    if (first_frame_ns == 0) first_frame_ns = rec.swap_ns;
    if (!engage_sent && rec.swap_ns - first_frame_ns > core::msToNs(1500)) {
      c.command(teleop::OperatorCommand::kEngage);
      engage_sent = true;
    }
  };
  hooks.on_hud_readback = [&](const renderer::RgbImage& img) {
    panels.push_back(img);
    engaged_at.push_back(engage_sent);
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_GE(panels.size(), 4u) << "the panel is redrawn at 5 Hz";
  const renderer::RgbImage& first = panels.front();
  EXPECT_EQ(first.width_px, renderer::kHudPanelWidthPx);
  EXPECT_EQ(first.height_px, renderer::kHudPanelHeightPx);
  writePpm(dir / "hud_first.ppm", first);
  writePpm(dir / "hud_last.ppm", panels.back());
  for (const auto& img : {std::cref(first), std::cref(panels.back())}) {
    const std::vector<int> bands = textBands(img);
    EXPECT_GE(bands.size(), 8u) << "fewer rows of text than status lines";
    int tall = 0;
    for (int h : bands) tall += h >= 10 ? 1 : 0;
    EXPECT_GE(tall, 8) << "glyph rows under 10 px are not readable";
  }
  // The text follows the run: the panels drawn before the engage differ from those after it
  // (the arm's line) by more than the changing numbers of one frame to the next.
  auto differing = [](const renderer::RgbImage& a, const renderer::RgbImage& b) {
    int n = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) n += a.rgb[i] != b.rgb[i] ? 1 : 0;
    return n;
  };
  const std::size_t after =
      std::find(engaged_at.begin(), engaged_at.end(), true) - engaged_at.begin();
  ASSERT_LT(after + 1, panels.size()) << "no panel after the engage";
  EXPECT_GT(differing(panels[after > 0 ? after - 1 : 0], panels.back()), 200);

  // What the runtime was handed (the recording layer between the loader and the runtime):
  // every frame with the eyes' layer also carried the quad.
  std::ifstream in(dir / "frames_submitted.log");
  ASSERT_TRUE(in) << kLayerNotLoaded;
  long long ns = 0;
  int layers = 0, quads = 0, with_layer = 0, with_hud = 0;
  double turn = 0, yaw = 0;
  while (in >> ns >> layers >> quads >> turn >> yaw) {
    if (layers == 0) continue;
    ++with_layer;
    if (layers == 2 && quads == 1) ++with_hud;
  }
  EXPECT_GT(with_layer, 10);
  EXPECT_GE(with_hud * 10, with_layer * 9)
      << "the HUD quad missing from frames: " << with_hud << " of " << with_layer;
}

// XR_KHR_opengl_enable's Xlib binding: the session on a GLX window's context (Xvfb here), the
// same loop, frames submitted and the frame code in the swapchain image; the window mirrors it.
TEST(OpenXrRun, GlxWindowBindingRunsTheSameLoop) {
  REQUIRE_RUNTIME();
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no X display (ctest starts an Xvfb)";
  const auto dir = freshDir("glx");
  app::AppConfig cfg =
      openXrConfig(dir, {"display.openxr_graphics=glx", "run.seconds=3", "pose.source=openxr",
                         "run.engage_at_start=true", "display.window_width_px=640"});
  LogCapture log;
  app::run::RunHooks hooks;
  hooks.readback_every = 3;
  int decoded = 0, mismatches = 0, readbacks = 0;
  std::int64_t frames = 0, failed = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    if (++readbacks == 3) writePpm(dir / "left_eye.ppm", img);
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      if (found.code.capture_ns != rec.capture_ns) ++mismatches;
    }
  };
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl&) {
    ++frames;
    if (rec.missed_vsync) ++failed;
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_NE(log.text().find("OpenGL on a GLX window"), std::string::npos) << log.text();
  EXPECT_GT(frames, 10);
  EXPECT_LE(failed * 10, frames) << "more than 10 % of xrEndFrame calls failed";
  EXPECT_GT(decoded, 0) << "no frame code in the left eye's swapchain image";
  EXPECT_EQ(mismatches, 0);
}

// ---- The life-cycle, driven through an API layer between the loader and the runtime ----

struct FaultLayer {
  explicit FaultLayer(const std::string& fault, const std::filesystem::path& log,
                      int after_frames = 30, int sleep_ms = 1500)
      : path("XR_API_LAYER_PATH", PERISCOPE_TEST_XR_FAULT_LAYER_DIR),
        enable("XR_ENABLE_API_LAYERS", "XR_APILAYER_PERISCOPE_fault"),
        which("PERISCOPE_XR_FAULT", fault),
        after("PERISCOPE_XR_FAULT_AFTER_FRAMES", std::to_string(after_frames)),
        sleep("PERISCOPE_XR_SLEEP_MS", std::to_string(sleep_ms)),
        log_file("PERISCOPE_XR_FAULT_LOG", log.string()) {}
  ScopedEnv path, enable, which, after, sleep, log_file;
};

// "<ns> <what>" lines the layer wrote: when each step happened (core::Clock, CLOCK_MONOTONIC).
std::map<std::string, core::TimestampNs> faultSteps(const std::filesystem::path& log) {
  std::map<std::string, core::TimestampNs> steps;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    const auto space = line.find(' ');
    if (space == std::string::npos) continue;
    steps.emplace(line.substr(space + 1), std::strtoll(line.c_str(), nullptr, 10));
  }
  return steps;
}

// The headset falls asleep for 1.5 s mid-run (VISIBLE -> SYNCHRONIZED -> STOPPING -> IDLE, then
// READY -> ... -> FOCUSED): the engaged arm disengages and holds at once — with a head source
// that keeps going, so it is not the stale-input watchdog holding it — no frames are submitted
// while asleep, the view comes back, and the arm stays held until the operator engages again.
TEST(OpenXrLifecycle, HeadsetSleepDisengagesTheArmAndTheViewComesBack) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  const auto dir = freshDir("sleep");
  const FaultLayer layer("sleep", dir / "fault.log", 25, 1500);
  app::AppConfig cfg = openXrConfig(dir, {"pose.source=synthetic", "run.engage_at_start=true",
                                          "run.seconds=6", "display.openxr_resolution_scale=0.5"});
  LogCapture log;
  struct Seen {
    core::TimestampNs swap_ns;
    std::uint64_t targets_sent;
    bool engaged;
  };
  std::vector<Seen> seen;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl& c) {
    seen.push_back({rec.swap_ns, c.robotStatus().targets_sent, c.robotStatus().engaged});
  };
  auto summary = app::run::runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const auto steps = faultSteps(dir / "fault.log");
  ASSERT_TRUE(steps.count("layer sleep")) << kLayerNotLoaded;
  ASSERT_TRUE(steps.count("asleep") && steps.count("ended") && steps.count("begun_again") &&
              steps.count("awake"))
      << "the layer did not go through sleep and wake";
  const core::TimestampNs asleep_ns = steps.at("asleep"), awake_ns = steps.at("awake");
  std::size_t before = 0, during = 0, after = 0;
  std::optional<Seen> last_before, first_after;
  for (const Seen& f : seen) {
    if (f.swap_ns < steps.at("ended")) {
      ++before;
      last_before = f;
    } else if (f.swap_ns < steps.at("begun_again")) {
      ++during;
    } else {
      ++after;
      if (!first_after) first_after = f;
      EXPECT_FALSE(f.engaged) << "the arm re-engaged by itself after the headset woke";
    }
  }
  EXPECT_GE(before, 20u);
  EXPECT_EQ(during, 0u) << "frames submitted while the headset slept";
  EXPECT_GE(after, 10u) << "the view did not come back after the sleep";
  ASSERT_TRUE(last_before && first_after);
  EXPECT_TRUE(last_before->engaged);
  EXPECT_GT(last_before->targets_sent, 20u) << "the arm was not following before the sleep";
  // While asleep: at most the targets of the frame or two until the disengage took effect (the
  // loop runs at 500 Hz: 150 is 0.3 s); after waking, none at all.
  EXPECT_LE(first_after->targets_sent - last_before->targets_sent, 150u)
      << "the arm kept following a head the operator could not see by";
  EXPECT_EQ(seen.back().targets_sent, first_after->targets_sent)
      << "the arm followed the head again after the headset woke";
  EXPECT_GT(awake_ns - asleep_ns, core::msToNs(1400));
  const std::string text = log.text();
  EXPECT_NE(text.find("arm disengaged, robot holds"), std::string::npos) << text;
  EXPECT_NE(text.find("session EXITING"), std::string::npos) << "no tidy end after waking";
}

// The session lost (announced with LOSS_PENDING, or XR_ERROR_SESSION_LOST out of the blue) and
// the runtime going away (instance loss): `periscope run` ends with exit 1 and one line naming
// it, not a crash; the engaged arm disengages at once and holds, and the telemetry is whole.
TEST(OpenXrLifecycle, SessionOrInstanceLossEndsTheRunWithTheReasonAndTheArmHeld) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  struct Case {
    const char* fault;
    const char* reason;
  };
  for (const Case& c : {Case{"loss_pending", "OpenXR session lost (LOSS_PENDING)"},
                        Case{"session_lost", "OpenXR xrWaitFrame failed: XR_ERROR_SESSION_LOST"},
                        Case{"instance_lost", "OpenXR instance loss pending"}}) {
    SCOPED_TRACE(c.fault);
    const auto dir = freshDir(std::string("loss_") + c.fault);
    const FaultLayer layer(c.fault, dir / "fault.log", 30);
    const auto r =
        test::runCommand(std::string(PERISCOPE_EXE) +
                         " --set telemetry.format=csv --set telemetry.directory=\"" + dir.string() +
                         "\" --set audio.enabled=false --set display.openxr_resolution_scale=0.5 "
                         "run --display openxr --pose synthetic --headless --seconds 20 --engage");
    EXPECT_EQ(r.exit_code, 1) << r.out;
    // One error line with the reason, and the run's orderly shutdown after it.
    std::size_t errors = 0;
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) {
      if (line.find("[error]") != std::string::npos) {
        ++errors;
        EXPECT_NE(line.find(c.reason), std::string::npos) << line;
      }
    }
    EXPECT_EQ(errors, 1u) << r.out;
    const auto reason_at = r.out.find(c.reason);
    ASSERT_NE(reason_at, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("arm disengaged, robot holds"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("robot loop stopped: robot commanded to hold"), std::string::npos)
        << r.out;
    // The arm stopped following within 200 ms of the fault (the head source kept going).
    const auto steps = faultSteps(dir / "fault.log");
    ASSERT_TRUE(steps.count(c.fault)) << "the layer never injected the fault";
    std::vector<std::string> h;
    const auto targets = readCsv(dir / "robot_target.csv", h);
    ASSERT_GT(targets.size(), 10u);
    const std::size_t t = col(h, "time_ns"), hold = col(h, "hold_flag");
    int late = 0;
    for (const auto& row : targets) {
      if (row[t] > steps.at(c.fault) + 200e6 && row[hold] == 0) ++late;
    }
    EXPECT_EQ(late, 0) << "targets streamed after the session was gone";
    std::vector<std::string> fh;
    const auto frames = readCsv(dir / "frames.csv", fh);
    EXPECT_GE(frames.size(), 25u) << "frames.csv lost rows";
    int torn = 0;
    for (const auto& row : frames) torn += row.size() != fh.size() ? 1 : 0;
    EXPECT_EQ(torn, 0) << "torn rows in frames.csv";
  }
}

// SIGTERM mid-session (the operator's quit): the session is asked to exit and runs through
// STOPPING to EXITING, exit 0, the summary printed and the robot told to hold.
TEST(OpenXrLifecycle, SigtermMidSessionEndsTheSessionTidily) {
  REQUIRE_RUNTIME();
  const auto dir = freshDir("sigterm");
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const auto r = test::runCommand(
      // --foreground: one SIGTERM, to periscope only (without it timeout signals its whole
      // process group as well, and a second SIGTERM is periscope's "kill me now").
      "timeout --foreground --preserve-status -s TERM 5 " + std::string(PERISCOPE_EXE) +
      " --set telemetry.format=csv --set telemetry.directory=\"" + dir.string() +
      "\" --set audio.enabled=false --set display.openxr_resolution_scale=0.5 "
      "run --display openxr --headless --seconds 60 --engage");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_LT(core::nsToS(core::Clock::nowNs() - start_ns), 20.0) << "the quit did not end the run";
  const auto focused = r.out.find("session FOCUSED");
  ASSERT_NE(focused, std::string::npos) << r.out;
  const auto stopping = r.out.find("session STOPPING", focused);
  EXPECT_NE(stopping, std::string::npos) << r.out;
  EXPECT_NE(r.out.find("session EXITING", stopping), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("periscope run: "), std::string::npos) << "no summary";
  EXPECT_NE(r.out.find("robot loop stopped: robot commanded to hold"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("[error]"), std::string::npos) << r.out;
}

// ---- Hold-to-run's controller enable ----

// One reading of the enable action: pressed or released only after xrSyncActions said XR_SUCCESS
// (its success codes for a session that is not focused or about to be lost read as nobody
// holding it) and only from a hand whose own read succeeded with an active input.
TEST(OpenXrEnableReading, OnlyAFocusedActiveInputCountsAsPressedOrReleased) {
  using renderer::XrHandEnable;
  const auto boolean = [](bool active, bool pressed) {
    XrActionStateBoolean s{};
    s.type = XR_TYPE_ACTION_STATE_BOOLEAN;
    s.isActive = active ? XR_TRUE : XR_FALSE;
    s.currentState = pressed ? XR_TRUE : XR_FALSE;
    return s;
  };
  const std::array<XrResult, 2> ok{XR_SUCCESS, XR_SUCCESS};
  const std::array<XrActionStateBoolean, 2> left_pressed{boolean(true, true), boolean(true, false)};
  using Hands = std::array<XrHandEnable, 2>;
  EXPECT_EQ(renderer::enableReadingOf(XR_SUCCESS, ok, left_pressed).hands,
            (Hands{XrHandEnable::kPressed, XrHandEnable::kReleased}));
  const Hands none{XrHandEnable::kUnavailable, XrHandEnable::kUnavailable};
  for (XrResult sync : {XR_SESSION_NOT_FOCUSED, XR_SESSION_LOSS_PENDING, XR_ERROR_SESSION_LOST,
                        XR_ERROR_RUNTIME_FAILURE, XR_ERROR_ACTIONSET_NOT_ATTACHED}) {
    EXPECT_EQ(renderer::enableReadingOf(sync, ok, left_pressed).hands, none)
        << "xrSyncActions " << renderer::xrResultName(sync) << " read as a held enable";
  }
  EXPECT_EQ(renderer::enableReadingOf(XR_SUCCESS, {XR_ERROR_SESSION_LOST, XR_SUCCESS}, left_pressed)
                .hands,
            (Hands{XrHandEnable::kUnavailable, XrHandEnable::kReleased}))
      << "a failed read of the left hand";
  EXPECT_EQ(renderer::enableReadingOf(XR_SUCCESS, ok, {boolean(false, true), boolean(false, false)})
                .hands,
            none)
      << "an inactive input (no controller) read as pressed or released";
}

// What the render thread saw of the arm, for the script on its own thread.
struct ArmSeen {
  std::atomic<bool> engaged{false}, quit{false};
  std::atomic<std::uint64_t> targets{0}, releases{0}, frames{0};
};

// Waits (generously: a loaded machine) for `done`; false if it never came.
bool waitUntil(const std::function<bool()>& done, double seconds = 30) {
  const core::TimestampNs give_up_ns = core::Clock::nowNs() + core::sToNs(seconds);
  while (!done()) {
    if (core::Clock::nowNs() > give_up_ns) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// `frames` more frames shown: time for the enable thread (1 kHz) to have acted many times over.
void waitFrames(const ArmSeen& arm, std::uint64_t frames) {
  const std::uint64_t until = arm.frames + frames;
  EXPECT_TRUE(waitUntil([&] { return arm.frames >= until || arm.quit; }) && !arm.quit)
      << "the frames stopped";
}

// Presses `button` until the arm engages: a press counts only after the runtime reported the
// hand released with the session focused, which happens some frames into the run.
bool pressUntilEngaged(test::MonadoRemote& remote, const ArmSeen& arm,
                       const std::function<void(test::RemoteData&, bool)>& button) {
  const core::TimestampNs give_up_ns = core::Clock::nowNs() + 60 * core::kNsPerS;
  while (!arm.engaged && !arm.quit && core::Clock::nowNs() < give_up_ns) {
    EXPECT_TRUE(remote.set([&](test::RemoteData& d) { button(d, false); }));
    waitFrames(arm, 5);
    EXPECT_TRUE(remote.set([&](test::RemoteData& d) { button(d, true); }));
    waitUntil([&] { return arm.engaged.load(); }, 2);
  }
  return arm.engaged;
}

void rightTrigger(test::RemoteData& d, bool down) {
  d.right.trigger_click = down;
  d.right.trigger_value = down ? 1.0f : 0.0f;
}
void leftSqueeze(test::RemoteData& d, bool down) {
  d.left.squeeze_value = down ? 1.0f : 0.0f;
}

app::AppConfig holdToRunConfig(const std::filesystem::path& dir) {
  // Frames on a loaded machine can be slow; this is not the video-stall test.
  return openXrConfig(dir, {"safety.enable=\"hold-to-run\"", "pose.source=synthetic",
                            "safety.hold_on_video_stall_ms=2000", "run.seconds=90",
                            "display.openxr_resolution_scale=0.5", "run.estop_socket=off"});
}

app::run::RunHooks armHooks(ArmSeen& arm) {
  app::run::RunHooks hooks;
  hooks.on_frame = [&arm](const teleop::FrameRecord&, app::run::RunControl& c) {
    const auto& st = c.robotStatus();
    arm.engaged = st.engaged;
    arm.targets = st.targets_sent;
    arm.releases = st.enable_releases;
    ++arm.frames;
    if (arm.quit) c.quit();
  };
  return hooks;
}

// Hold-to-run on Monado's remote Index controllers, the whole run in this process: the trigger
// pressed engages and targets go out, released holds (one enable release, no more targets);
// the controller going inactive with the trigger still down holds, and coming back with it down
// engages nothing; the other hand's squeeze engages; no controller at all holds.
TEST(OpenXrControllerEnable, TriggerHoldsTheEnableAndAnInactiveControllerReleasesIt) {
  REQUIRE_RUNTIME();
  const auto dir = freshDir("controller_enable");
  test::MonadoRemote remote(dir / "config");
  LogCapture log;
  ArmSeen arm;
  std::string script_error;
  std::thread script([&] {
    if (script_error = remote.connect(core::Clock::nowNs() + 60 * core::kNsPerS);
        !script_error.empty()) {
      arm.quit = true;
      return;
    }
    const auto released = [&](std::uint64_t n) {
      return waitUntil([&] { return !arm.engaged && arm.releases == n; });
    };
    EXPECT_TRUE(pressUntilEngaged(remote, arm, rightTrigger)) << "the trigger never engaged";
    const std::uint64_t at_engage = arm.targets;
    EXPECT_TRUE(waitUntil([&] { return arm.targets > at_engage + 20; })) << "no targets";
    EXPECT_TRUE(remote.set([](test::RemoteData& d) { rightTrigger(d, false); }));
    EXPECT_TRUE(released(1)) << "the trigger's release did not hold the arm";
    const std::uint64_t at_release = arm.targets;
    waitFrames(arm, 30);
    EXPECT_EQ(arm.targets, at_release) << "targets after the release";

    EXPECT_TRUE(pressUntilEngaged(remote, arm, rightTrigger));
    EXPECT_TRUE(
        remote.set([](test::RemoteData& d) { d.right.active = false; }));  // trigger still down
    EXPECT_TRUE(released(2)) << "an inactive controller still held the enable";
    EXPECT_TRUE(remote.set([](test::RemoteData& d) { d.right.active = true; }));
    waitFrames(arm, 60);
    EXPECT_FALSE(arm.engaged) << "the controller came back with the trigger down and engaged";
    EXPECT_EQ(arm.releases, 2u);

    EXPECT_TRUE(remote.set([](test::RemoteData& d) { rightTrigger(d, false); }));
    EXPECT_TRUE(pressUntilEngaged(remote, arm, leftSqueeze)) << "the left squeeze never engaged";
    EXPECT_TRUE(remote.set([](test::RemoteData& d) { d.left.active = d.right.active = false; }));
    EXPECT_TRUE(released(3)) << "no controller at all, and the enable still held";
    arm.quit = true;
  });
  auto summary = app::run::runPeriscope(holdToRunConfig(dir), armHooks(arm));
  arm.quit = true;
  script.join();
  ASSERT_TRUE(script_error.empty()) << script_error;
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const std::string text = log.text();
  EXPECT_NE(text.find("controller enable: bound to left valve/index_controller, right "
                      "valve/index_controller"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("the arm follows only while an OpenXR controller's trigger or squeeze is "
                      "held"),
            std::string::npos)
      << text;
  EXPECT_NE(summary->arm_status.find("enable inputs: an OpenXR controller's trigger or squeeze"),
            std::string::npos)
      << summary->arm_status;
  // robot_target.csv: each release wrote its hold row, reason 10 (enable released).
  std::vector<std::string> h;
  const auto rows = readCsv(dir / "robot_target.csv", h);
  int release_rows = 0;
  for (const auto& row : rows)
    release_rows += row[col(h, "hold_flag")] == 1 && row[col(h, "hold_reason_code")] == 10;
  EXPECT_EQ(release_rows, 3);
}

// The session loses the input focus (the recording layer: FOCUSED -> VISIBLE, and xrSyncActions
// says XR_SESSION_NOT_FOCUSED while the runtime's states still read pressed) with the trigger
// held: the enable is released and the arm holds; focus back with the trigger still down engages
// nothing; a new press does.
TEST(OpenXrControllerEnable, LosingTheFocusReleasesTheEnable) {
  if (ranAloneInAChildProcess()) return;
  REQUIRE_RUNTIME();
  const auto dir = freshDir("controller_focus");
  test::MonadoRemote remote(dir / "config");
  const auto focus_file = dir / "unfocused";
  const FaultLayer layer("none", dir / "fault.log");
  const ScopedEnv focus("PERISCOPE_XR_FOCUS_FILE", focus_file.string());
  ArmSeen arm;
  std::string script_error;
  std::thread script([&] {
    if (script_error = remote.connect(core::Clock::nowNs() + 60 * core::kNsPerS);
        !script_error.empty()) {
      arm.quit = true;
      return;
    }
    EXPECT_TRUE(pressUntilEngaged(remote, arm, rightTrigger)) << "the trigger never engaged";
    std::ofstream(focus_file) << "\n";
    EXPECT_TRUE(waitUntil([&] { return !arm.engaged && arm.releases == 1; }))
        << "the session lost the focus and the enable stayed held";
    const std::uint64_t at_release = arm.targets;
    std::filesystem::remove(focus_file);
    EXPECT_TRUE(waitUntil([&] { return faultSteps(dir / "fault.log").count("focused") > 0; }))
        << "the layer never gave the focus back";
    waitFrames(arm, 60);
    EXPECT_FALSE(arm.engaged) << "the focus came back with the trigger down and engaged";
    EXPECT_EQ(arm.targets, at_release) << "targets while the trigger was held through it";
    EXPECT_TRUE(pressUntilEngaged(remote, arm, rightTrigger)) << "a new press did not engage";
    arm.quit = true;
  });
  auto summary = app::run::runPeriscope(holdToRunConfig(dir), armHooks(arm));
  arm.quit = true;
  script.join();
  ASSERT_TRUE(script_error.empty()) << script_error;
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const auto steps = faultSteps(dir / "fault.log");
  ASSERT_TRUE(steps.count("layer none")) << kLayerNotLoaded;
  EXPECT_TRUE(steps.count("unfocused"));
}

}  // namespace
}  // namespace periscope
