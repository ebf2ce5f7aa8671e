// tests/test_run_estop_window.cpp — Space taps in a real GLFW window under Xvfb while the
// render loop is slowed to 200 ms a frame: press and release land inside one frame, 100 times,
// and every one stops the arm, each hold on the wire within milliseconds of the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <thread>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"

// Last: it includes Xlib, whose macros (Status, Bool) would rename the project's types.
#include "estop_test_support.h"

namespace periscope::app::run {
namespace {

using test::commandSendTimes;
using test::FakeKeyboard;

TEST(RunEstopWindow, HundredSameFrameTapsUnderASlowRenderLoopAllStopTheArm) {
  ASSERT_NE(std::getenv("DISPLAY"), nullptr) << "needs the Xvfb fixture";
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_run_estop_window_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto loaded = loadAppConfig(
      std::nullopt,
      {"display.mode=windowed", "display.window_width_px=320", "display.window_height_px=180",
       "audio.enabled=false", "run.hud=false", "run.engage_at_start=true", "run.seconds=40",
       // 200 ms frames on purpose: not a video stall here.
       "safety.hold_on_video_stall_ms=2000", "run.estop_socket=off", "telemetry.format=\"csv\"",
       "telemetry.directory=\"" + dir.string() + "\""});
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  FakeKeyboard kb;
  ASSERT_TRUE(kb.ok()) << "no X connection";
  constexpr int kTaps = 100, kTapsPerFrame = 5;
  std::vector<core::TimestampNs> tap_ns;
  teleop::RobotLoopStatus last;
  std::uint64_t count_before_frame = 0;
  int frames_with_taps = 0, late_frames = 0;
  RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    last = c.robotStatus();
    if (tap_ns.empty() && (last.targets_sent < 20 || !kb.find())) return;
    if (static_cast<int>(tap_ns.size()) < kTaps) {
      // This frame takes 200 ms: five taps, each press and release back to back, 40 ms apart.
      count_before_frame = last.estop_count;
      ++frames_with_taps;
      for (int i = 0; i < kTapsPerFrame; ++i) {
        tap_ns.push_back(core::Clock::nowNs());
        kb.tap(XK_space, tap_ns.back());
        std::this_thread::sleep_for(std::chrono::milliseconds(40));
      }
      return;
    }
    if (++late_frames > 5) c.quit();
  };
  auto summary = runPeriscope(loaded->config, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_EQ(static_cast<int>(tap_ns.size()), kTaps) << "the arm never streamed or no window";
  EXPECT_EQ(last.estop_count, static_cast<std::uint64_t>(kTaps))
      << "of " << kTaps << " taps, " << last.estop_count << " stopped the arm";
  EXPECT_TRUE(last.emergency_stop);
  EXPECT_FALSE(last.engaged);

  // Key -> hold on the wire: the first RAPID command sent after each tap is its 'H'.
  const auto sends = commandSendTimes(dir / "commands.csv");
  std::vector<double> latency_ms;
  for (const auto t : tap_ns) {
    const auto it = std::lower_bound(sends.begin(), sends.end(), t);
    if (it != sends.end()) latency_ms.push_back(core::nsToMs(*it - t));
  }
  ASSERT_EQ(latency_ms.size(), tap_ns.size());
  std::sort(latency_ms.begin(), latency_ms.end());
  const double p50 = latency_ms[latency_ms.size() / 2];
  const double p99 = latency_ms[latency_ms.size() * 99 / 100];
  std::printf("key -> hold on the wire: p50 %.2f ms, p99 %.2f ms, max %.2f ms; frame 200 ms\n", p50,
              p99, latency_ms.back());
  // Generous on a loaded machine; the point is that it is far below one 200 ms frame.
  EXPECT_LT(p99, 100.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace periscope::app::run
