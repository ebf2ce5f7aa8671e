// tests/test_run_window.cpp — `periscope run` in a real GLFW window under Xvfb with the HUD:
// the X server's own picture of the window shows the capture the telemetry names.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "capture/frame_code.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

TEST(RunWindow, WindowedRunWithHudShowsTheNamedCapture) {
  ASSERT_NE(std::getenv("DISPLAY"), nullptr) << "needs the Xvfb fixture";
  const auto dir = test::freshTempDir("run_window");
  auto loaded = loadAppConfig(
      std::nullopt, {"display.mode=windowed", "display.window_width_px=960",
                     "display.window_height_px=540", "audio.enabled=false", "run.hud=true",
                     "run.engage_at_start=true", "pose.synthetic_fast_segments=false",
                     "run.seconds=4", "telemetry.directory=\"" + dir.string() + "\""});
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  RunHooks hooks;
  hooks.readback_every = 4;
  int shots = 0, decoded = 0, mismatches = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    ++shots;
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      // The X server shows the frame swapped just before the screenshot: the newest one.
      if (found.code.capture_ns != rec.capture_ns) ++mismatches;
    }
    cv::Mat m(img.height_px, img.width_px, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite((dir / "window.png").string(), bgr);
  };
  auto summary = runPeriscope(loaded->config, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(shots, 1);
  EXPECT_GT(decoded, 0) << "no frame code on screen (see " << dir / "window.png"
                        << ")";
  // A screenshot may catch the next swap already on screen; allow that one-frame race, but
  // most screenshots must name exactly the frame telemetry says was shown.
  EXPECT_LE(mismatches * 4, decoded) << mismatches << " of " << decoded;
}

}  // namespace
}  // namespace periscope::app::run
