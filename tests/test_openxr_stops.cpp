// tests/test_openxr_stops.cpp — the stop inputs on the OpenXR path: the one display loop starts
// them on its target's X11 window, here the GLX mirror of an OpenXR session on Monado, so Space
// in that window stops the arm as it does in a monitor window (docs/safety.md, stop inputs).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"

// Last: it includes Xlib, whose macros (Status, Bool) would rename the project's types.
#include "estop_test_support.h"

namespace periscope::app::run {
namespace {

bool haveRuntime() {
  const char* json = std::getenv("XR_RUNTIME_JSON");
  return json && std::filesystem::exists(json);
}

TEST(OpenXrStops, SpaceInTheMirrorWindowStopsTheArm) {
  if (!haveRuntime())
    GTEST_SKIP()
        << "no OpenXR runtime: set XR_RUNTIME_JSON (docs/openxr.md, \"Testing on Monado\")";
  ASSERT_NE(std::getenv("DISPLAY"), nullptr) << "needs the Xvfb fixture";
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_openxr_stops_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto loaded = loadAppConfig(
      std::nullopt, {"display.mode=openxr", "display.openxr_graphics=glx",
                     "display.window_width_px=640", "display.openxr_resolution_scale=4",
                     "audio.enabled=false", "run.hud=false", "run.engage_at_start=true",
                     "run.seconds=30", "safety.hold_on_video_stall_ms=2000", "run.estop_socket=off",
                     "telemetry.format=\"csv\"", "telemetry.directory=\"" + dir.string() + "\""});
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  test::FakeKeyboard kb;
  ASSERT_TRUE(kb.ok()) << "no X connection";
  core::TimestampNs tap_ns = 0;
  teleop::RobotLoopStatus at_tap, last;
  int frames_after = 0;
  RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    last = c.robotStatus();
    if (tap_ns == 0) {
      if (last.targets_sent < 20 || !kb.find("Periscope (OpenXR mirror)")) return;
      at_tap = last;
      tap_ns = core::Clock::nowNs();
      kb.tap(XK_space, tap_ns);
      return;
    }
    // A few frames after the stop (it acts on its own thread, not through a frame).
    if (last.emergency_stop && ++frames_after > 5) c.quit();
    if (core::Clock::nowNs() - tap_ns > core::sToNs(10)) c.quit();
  };
  auto summary = runPeriscope(loaded->config, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_NE(tap_ns, 0) << "the arm never streamed, or no mirror window";
  EXPECT_TRUE(at_tap.engaged) << "engaged before the tap";
  EXPECT_EQ(last.estop_count, 1u);
  EXPECT_TRUE(last.emergency_stop) << "Space in the OpenXR mirror window did not stop the arm";
  EXPECT_FALSE(last.engaged);
  // The hold is on the wire: the first RAPID command after the tap.
  const auto sends = test::commandSendTimes(dir / "commands.csv");
  const auto it = std::lower_bound(sends.begin(), sends.end(), tap_ns);
  EXPECT_NE(it, sends.end()) << "no command after the tap";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace periscope::app::run
