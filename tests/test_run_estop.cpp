// tests/test_run_estop.cpp — `periscope run`'s stop inputs that need no window focus (the
// control socket `periscope estop` sends to, a joystick button) and the stop commanded from
// other threads while the render loop is slow: every stop acts, none waits for a frame.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/joystick.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "teleop/operator_input.h"

namespace periscope::app::run {
namespace {

std::filesystem::path freshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("periscope_test_run_estop_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

AppConfig configFor(const std::filesystem::path& dir, std::vector<std::string> extra) {
  std::vector<std::string> o = {
      "display.mode=headless",
      "display.window_width_px=480",
      "display.window_height_px=270",
      "audio.enabled=false",
      "telemetry.enabled=false",
      "run.engage_at_start=true",
      "run.seconds=20",
      "run.estop_socket=\"" + (dir / "estop.sock").string() + "\"",
  };
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = loadAppConfig(std::nullopt, o);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? loaded->config : AppConfig{};
}

// Runs with a render loop slowed to `frame_sleep_ms` per frame; once the arm streams, `stop`
// is called once from the test's own thread (not the render thread). Returns the status of
// the last frame and the time from the stop to the status showing it latched.
struct StopRun {
  teleop::RobotLoopStatus last;
  core::TimestampNs stop_ns = 0;        // when the test thread began the stop
  std::uint64_t targets_when_seen = 0;  // at the first frame showing the stop
};

StopRun runAndStop(const AppConfig& cfg, int frame_sleep_ms, const std::function<void()>& stop) {
  StopRun out;
  std::atomic<bool> streaming{false};
  std::atomic<core::TimestampNs> stop_ns{0};
  int frames_after = 0;
  RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    out.last = c.robotStatus();
    if (out.last.targets_sent > 20) streaming = true;
    if (out.last.emergency_stop && frames_after++ == 0)
      out.targets_when_seen = out.last.targets_sent;
    if (frames_after > 3) c.quit();
    std::this_thread::sleep_for(std::chrono::milliseconds(frame_sleep_ms));
  };
  std::thread stopper([&] {
    const auto give_up = core::Clock::nowNs() + 20 * core::kNsPerS;
    while (!streaming && core::Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    stop_ns = core::Clock::nowNs();
    stop();
  });
  auto summary = runPeriscope(cfg, hooks);
  stopper.join();
  EXPECT_TRUE(summary.ok()) << summary.error().message;
  out.stop_ns = stop_ns;
  return out;
}

TEST(RunEstop, ControlSocketStopHoldsTheArmWithoutAWindow) {
  const auto dir = freshDir("socket");
  const AppConfig cfg = configFor(dir, {});
  const auto r = runAndStop(cfg, 200, [&] {
    // A slow frame is in progress: the socket's thread must act without it.
    ASSERT_TRUE(teleop::sendEstop((dir / "estop.sock").string()).ok());
  });
  EXPECT_TRUE(r.last.emergency_stop);
  EXPECT_FALSE(r.last.engaged);
  EXPECT_EQ(r.last.estop_count, 1u);
  ASSERT_NE(r.last.estop_ns, 0);
  // The stop's own time: when the socket thread received it, long before the next frame.
  EXPECT_LT(r.last.estop_ns - r.stop_ns, 100 * core::kNsPerMs);
  EXPECT_EQ(r.last.targets_sent, r.targets_when_seen) << "targets kept flowing after the stop";
  EXPECT_FALSE(std::filesystem::exists(dir / "estop.sock")) << "the socket file outlived the run";
  // Nobody listening any more: `periscope estop` says so.
  const auto late = teleop::sendEstop((dir / "estop.sock").string());
  ASSERT_FALSE(late.ok());
  EXPECT_NE(late.error().message.find("estop.sock"), std::string::npos);
}

TEST(RunEstop, JoystickButtonStopsTheArmWithoutAWindow) {
  const auto dir = freshDir("joystick");
  const auto js = dir / "js0";
  ASSERT_EQ(::mkfifo(js.c_str(), 0600), 0);
  // Held open for writing (like a joystick driver) so the run's end never sees a hang-up.
  const int w = ::open(js.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(w, 0);
  const AppConfig cfg = configFor(
      dir, {"run.estop_joystick_device=\"" + js.string() + "\"", "run.estop_joystick_button=3"});
  const auto r = runAndStop(cfg, 200, [&] {
    const auto send = [&](std::uint8_t type, std::uint8_t number, std::int16_t value) {
      js_event e{};
      e.type = type;
      e.number = number;
      e.value = value;
      ASSERT_EQ(::write(w, &e, sizeof(e)), static_cast<ssize_t>(sizeof(e)));
    };
    send(JS_EVENT_BUTTON | JS_EVENT_INIT, 3, 1);  // initial state: not a press
    send(JS_EVENT_BUTTON, 1, 1);                  // another button
    send(JS_EVENT_AXIS, 3, 1);                    // an axis with the same number
    send(JS_EVENT_BUTTON, 3, 1);                  // the stop button: press...
    send(JS_EVENT_BUTTON, 3, 0);                  // ...and release
  });
  ::close(w);
  EXPECT_TRUE(r.last.emergency_stop);
  EXPECT_EQ(r.last.estop_count, 1u) << "only the configured button's press stops";
  EXPECT_LT(r.last.estop_ns - r.stop_ns, 100 * core::kNsPerMs);
}

// Stops from several threads at once while targets stream: every stop is counted, and once
// one has returned no target reaches the link (ThreadSanitizer runs this too).
TEST(RunEstop, StopInputsFromOtherThreadsAllAct) {
  const auto dir = freshDir("threads");
  const AppConfig cfg = configFor(dir, {"run.estop_socket=off"});
  std::atomic<int> sent{0};
  RunHooks hooks;
  teleop::RobotLoopStatus last;
  bool fired = false;
  std::vector<std::thread> threads;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& c) {
    last = c.robotStatus();
    if (!fired && last.targets_sent > 20) {
      fired = true;
      for (int t = 0; t < 4; ++t)
        threads.emplace_back([&c, &sent] {
          for (int i = 0; i < 25; ++i) {
            c.command(teleop::OperatorCommand::kEmergencyStop);
            ++sent;
          }
        });
      for (auto& t : threads) t.join();
    } else if (fired && last.estop_count == 100) {
      c.quit();
    }
  };
  auto summary = runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(sent.load(), 100);
  EXPECT_EQ(last.estop_count, 100u);
  EXPECT_TRUE(last.emergency_stop);
}

TEST(RunEstop, ABusySocketPathIsAnErrorWhenNamedAndOtherwiseAWarning) {
  const auto dir = freshDir("busy");
  const auto path = (dir / "estop.sock").string();
  teleop::EstopInputOptions o;
  o.socket_path = path;
  auto first = teleop::EstopInputs::start(o, [](core::TimestampNs, teleop::EstopSource) {});
  ASSERT_TRUE(first) << first.error().message;
  auto second = teleop::EstopInputs::start(o, [](core::TimestampNs, teleop::EstopSource) {});
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
  o.socket_path = (dir / std::string(120, 'x')).string();
  auto too_long = teleop::EstopInputs::start(o, [](core::TimestampNs, teleop::EstopSource) {});
  ASSERT_FALSE(too_long);
  o.socket_path.clear();
  o.joystick_device = (dir / "no-such-js").string();
  auto no_js = teleop::EstopInputs::start(o, [](core::TimestampNs, teleop::EstopSource) {});
  ASSERT_FALSE(no_js);
  EXPECT_NE(no_js.error().message.find("no-such-js"), std::string::npos);
}

}  // namespace
}  // namespace periscope::app::run
