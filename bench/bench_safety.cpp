// bench/bench_safety.cpp — the safety path's timing goals, each measured on a real
// `periscope run`:
//  - key event -> hold command on the wire (RAPID 'H' in commands.csv), with the render loop
//    slowed to a given frame time: p99 <= 5 ms whatever the frame time (needs an X display:
//    Xvfb; the figure is printed next to the measured frame time);
//  - hold-to-run: the enable key's release -> hold on the wire, measured the same way, with
//    the same frame times: p99 <= 5 ms, and every release disengages the arm;
//  - hold-to-run with display.mode = openxr: an OpenXR controller's trigger (Monado's remote
//    driver, XR_RUNTIME_JSON) released -> hold on the wire, the same way and frame times;
//  - EGM at 250 Hz for 10 s against an independent robot-side emulator written from ABB's
//    egm.proto, while the run renders: 0 unanswered, reply p99 <= 1 ms. Run it under
//    /work/shared/tools/with-load (two busy CPU loops) for the goal's conditions.
//
// Each benchmark is one run (Iterations(1)); the figures are its JSON counters, the goals
// beside them (goal_* counters). The load average at the start is recorded (load_avg_1min):
// on a shared machine it says how much other work competed for the CPUs.
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "core/clock.h"
#include "egm_robot_emulator.h"
#include "loopback_ports.h"
#include "monado_remote.h"

#if PERISCOPE_WITH_X11
// Last: it includes Xlib, whose macros (Status, Bool) would rename the project's types.
#include "estop_test_support.h"
#endif

namespace {

namespace fs = std::filesystem;
using namespace periscope;
using core::Clock;

double loadAverage1Min() {
  std::ifstream in("/proc/loadavg");
  double l = -1;
  in >> l;
  return l;
}

// p in [0, 1] of sorted samples; 0 if none.
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  return sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(p * sorted.size()))];
}

#if PERISCOPE_WITH_X11

using test::commandSendTimes;
using test::FakeKeyboard;

// The right trigger pressed for 15-45 ms and released, `n` times at random gaps, once a first
// press has engaged the arm (a press counts only after the runtime reported the hand released
// with the session focused). Each release's time goes to `release_ns`. Empty, or why not.
std::string pressAndRelease(test::MonadoRemote& remote, int n, int seed,
                            const std::atomic<bool>& engaged,
                            std::vector<core::TimestampNs>& release_ns) {
  if (auto why = remote.connect(Clock::nowNs() + 120 * core::kNsPerS); !why.empty()) return why;
  const auto trigger = [&](bool down, core::TimestampNs* sent_ns = nullptr) {
    return remote.set(
        [down](test::RemoteData& d) {
          d.right.trigger_click = down;
          d.right.trigger_value = down ? 1.0f : 0.0f;
        },
        sent_ns);
  };
  const auto give_up = Clock::nowNs() + 120 * core::kNsPerS;
  while (!engaged && Clock::nowNs() < give_up) {
    trigger(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    trigger(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
  }
  if (!engaged) return "the controller's trigger never engaged the arm within 120 s";
  std::mt19937 rng(static_cast<unsigned>(seed) + 13);
  std::uniform_int_distribution<int> gap_ms(15, 45);
  for (int i = 0; i < n; ++i) {
    if (i > 0 && !trigger(true)) return "the remote driver's socket closed";
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
    core::TimestampNs t = 0;
    if (!trigger(false, &t)) return "the remote driver's socket closed";
    release_ns.push_back(t);
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last hold's row
  return {};
}

// Space taps (press and release back to back) at random moments, independent of the frames,
// while every frame is slowed by `frame_ms` (0: the loop's own pace). Each tap's latency is
// the time to the first RAPID command on the wire after it: its 'H'.
void BM_KeyToHoldOnTheWire(benchmark::State& state) {
  const int frame_ms = static_cast<int>(state.range(0));
  constexpr int kTaps = 200;
  if (!std::getenv("DISPLAY")) {
    state.SkipWithError("needs an X display (e.g. Xvfb :57 & DISPLAY=:57)");
    return;
  }
  FakeKeyboard kb;
  if (!kb.ok()) {
    state.SkipWithError("cannot open the X display");
    return;
  }
  const fs::path dir =
      fs::temp_directory_path() / ("periscope_bench_key_to_wire_" + std::to_string(::getpid()) +
                                   "_" + std::to_string(frame_ms));
  fs::remove_all(dir);
  auto loaded = app::loadAppConfig(
      std::nullopt,
      {"display.mode=windowed", "display.window_width_px=320", "display.window_height_px=180",
       "audio.enabled=false", "run.hud=false", "run.engage_at_start=true", "run.seconds=60",
       // Frames slowed to 200 ms on purpose: not a video stall here.
       "safety.hold_on_video_stall_ms=2000", "run.estop_socket=off", "telemetry.format=\"csv\"",
       "telemetry.directory=\"" + dir.string() + "\""});
  if (!loaded) {
    state.SkipWithError(loaded.error().message.c_str());
    return;
  }
  const double load = loadAverage1Min();
  std::atomic<bool> streaming{false}, taps_done{false};
  std::atomic<std::uint64_t> stops{0};
  std::vector<core::TimestampNs> tap_ns;
  std::vector<double> frame_interval_ms;
  core::TimestampNs last_frame_ns = 0;
  int frames_after = 0;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, app::run::RunControl& c) {
    const auto& st = c.robotStatus();
    stops = st.estop_count;
    if (st.targets_sent >= 20) streaming = true;
    const core::TimestampNs now = Clock::nowNs();
    if (streaming && !taps_done && last_frame_ns != 0)
      frame_interval_ms.push_back(core::nsToMs(now - last_frame_ns));
    last_frame_ns = now;
    if (taps_done && ++frames_after > 3) c.quit();
    if (frame_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(frame_ms));
  };
  std::thread tapper([&] {
    const auto give_up = Clock::nowNs() + 30 * core::kNsPerS;
    while ((!streaming || !kb.find()) && Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::mt19937 rng(static_cast<unsigned>(frame_ms) + 7);
    std::uniform_int_distribution<int> gap_ms(15, 45);
    for (int i = 0; i < kTaps && Clock::nowNs() < give_up + 30 * core::kNsPerS; ++i) {
      tap_ns.push_back(Clock::nowNs());
      kb.tap(XK_space, tap_ns.back());
      std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last hold's row
    taps_done = true;
  });
  std::optional<core::Result<app::run::RunSummary>> summary;
  for (auto _ : state) summary = app::run::runPeriscope(loaded->config, hooks);
  taps_done = true;
  tapper.join();
  if (!*summary) {
    state.SkipWithError(summary->error().message.c_str());
    return;
  }
  const auto sends = commandSendTimes(dir / "commands.csv");
  if (sends.empty()) {
    state.SkipWithError("no command in commands.csv: nothing to time (telemetry.format?)");
    return;
  }
  std::vector<double> latency_ms;
  for (const auto t : tap_ns) {
    const auto it = std::lower_bound(sends.begin(), sends.end(), t);
    if (it != sends.end()) latency_ms.push_back(core::nsToMs(*it - t));
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  std::sort(frame_interval_ms.begin(), frame_interval_ms.end());
  state.counters["frame_ms_p50"] = percentile(frame_interval_ms, 0.5);
  state.counters["key_to_wire_p50_ms"] = percentile(latency_ms, 0.5);
  state.counters["key_to_wire_p99_ms"] = percentile(latency_ms, 0.99);
  state.counters["key_to_wire_max_ms"] = latency_ms.empty() ? 0.0 : latency_ms.back();
  state.counters["goal_key_to_wire_p99_ms"] = 5.0;
  state.counters["taps"] = static_cast<double>(tap_ns.size());
  state.counters["stops"] = static_cast<double>(stops.load());
  state.counters["holds_on_wire"] = static_cast<double>(latency_ms.size());
  state.counters["load_avg_1min"] = load;
  std::printf(
      "frame %.1f ms (slowed by %d ms): key -> hold on the wire p50 %.2f ms, p99 %.2f ms, "
      "max %.2f ms; %zu taps, %llu stops; load average %.1f\n",
      percentile(frame_interval_ms, 0.5), frame_ms, percentile(latency_ms, 0.5),
      percentile(latency_ms, 0.99), latency_ms.empty() ? 0.0 : latency_ms.back(), tap_ns.size(),
      static_cast<unsigned long long>(stops.load()), load);
  fs::remove_all(dir);
}
BENCHMARK(BM_KeyToHoldOnTheWire)
    ->ArgName("frame_slowed_ms")
    ->Arg(0)
    ->Arg(50)
    ->Arg(200)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// Hold-to-run (safety.enable = "hold-to-run"): the E key held for 15-45 ms, then released, 200
// times at random moments independent of the frames, while every frame is slowed by `frame_ms`.
// Each release's latency is the time to the first RAPID command on the wire after it (its 'H'),
// as BM_KeyToHoldOnTheWire measures the stop. Every release must disengage the arm.
void BM_EnableReleaseToHoldOnTheWire(benchmark::State& state) {
  const int frame_ms = static_cast<int>(state.range(0));
  constexpr int kReleases = 200;
  if (!std::getenv("DISPLAY")) {
    state.SkipWithError("needs an X display (e.g. Xvfb :57 & DISPLAY=:57)");
    return;
  }
  FakeKeyboard kb;
  if (!kb.ok()) {
    state.SkipWithError("cannot open the X display");
    return;
  }
  const fs::path dir =
      fs::temp_directory_path() / ("periscope_bench_enable_to_wire_" + std::to_string(::getpid()) +
                                   "_" + std::to_string(frame_ms));
  fs::remove_all(dir);
  auto loaded = app::loadAppConfig(
      std::nullopt,
      {"display.mode=windowed", "display.window_width_px=320", "display.window_height_px=180",
       "audio.enabled=false", "run.hud=false", "safety.enable=\"hold-to-run\"",
       // Frames slowed to 200 ms on purpose: not a video stall here.
       "safety.hold_on_video_stall_ms=2000", "run.seconds=180", "run.estop_socket=off",
       "telemetry.format=\"csv\"",  // the holds are read from commands.csv
       "telemetry.directory=\"" + dir.string() + "\""});
  if (!loaded) {
    state.SkipWithError(loaded.error().message.c_str());
    return;
  }
  const double load = loadAverage1Min();
  std::atomic<bool> shown{false}, done{false};
  std::atomic<std::uint64_t> releases_disengaged{0};
  std::vector<core::TimestampNs> release_ns;
  std::vector<double> frame_interval_ms;
  core::TimestampNs last_frame_ns = 0;
  int frames_after = 0;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl& c) {
    releases_disengaged = c.robotStatus().enable_releases;
    if (rec.display_index > 3) shown = true;
    const core::TimestampNs now = Clock::nowNs();
    if (shown && !done && last_frame_ns != 0)
      frame_interval_ms.push_back(core::nsToMs(now - last_frame_ns));
    last_frame_ns = now;
    if (done && ++frames_after > 3) c.quit();
    if (frame_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(frame_ms));
  };
  std::atomic<bool> found{false};
  std::thread holder([&] {
    // A loaded machine may take tens of seconds to open the window: keys sent before it would
    // go nowhere.
    const auto give_up = Clock::nowNs() + 120 * core::kNsPerS;
    while ((!shown || !kb.find()) && Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    found = shown && kb.find();
    if (!found) {
      done = true;
      return;
    }
    std::mt19937 rng(static_cast<unsigned>(frame_ms) + 11);
    std::uniform_int_distribution<int> gap_ms(15, 45);
    for (int i = 0; i < kReleases; ++i) {
      kb.press(XK_e, Clock::nowNs());
      std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
      release_ns.push_back(Clock::nowNs());
      kb.release(XK_e, release_ns.back());
      std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last hold's row
    done = true;
  });
  std::optional<core::Result<app::run::RunSummary>> summary;
  for (auto _ : state) summary = app::run::runPeriscope(loaded->config, hooks);
  done = true;
  holder.join();
  if (!*summary) {
    state.SkipWithError(summary->error().message.c_str());
    return;
  }
  if (!found) {
    state.SkipWithError("the run's window did not show within 120 s");
    return;
  }
  const auto sends = commandSendTimes(dir / "commands.csv");
  if (sends.empty()) {
    state.SkipWithError("no command in commands.csv: nothing to time (telemetry.format?)");
    return;
  }
  std::vector<double> latency_ms;
  for (const auto t : release_ns) {
    const auto it = std::lower_bound(sends.begin(), sends.end(), t);
    if (it != sends.end()) latency_ms.push_back(core::nsToMs(*it - t));
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  std::sort(frame_interval_ms.begin(), frame_interval_ms.end());
  state.counters["frame_ms_p50"] = percentile(frame_interval_ms, 0.5);
  state.counters["release_to_wire_p50_ms"] = percentile(latency_ms, 0.5);
  state.counters["release_to_wire_p99_ms"] = percentile(latency_ms, 0.99);
  state.counters["release_to_wire_max_ms"] = latency_ms.empty() ? 0.0 : latency_ms.back();
  state.counters["goal_release_to_wire_p99_ms"] = 5.0;
  state.counters["releases"] = static_cast<double>(release_ns.size());
  state.counters["releases_disengaged"] = static_cast<double>(releases_disengaged.load());
  state.counters["holds_on_wire"] = static_cast<double>(latency_ms.size());
  state.counters["load_avg_1min"] = load;
  std::printf(
      "frame %.1f ms (slowed by %d ms): enable release -> hold on the wire p50 %.2f ms, p99 "
      "%.2f ms, max %.2f ms; %zu releases, %llu disengaged; load average %.1f\n",
      percentile(frame_interval_ms, 0.5), frame_ms, percentile(latency_ms, 0.5),
      percentile(latency_ms, 0.99), latency_ms.empty() ? 0.0 : latency_ms.back(), release_ns.size(),
      static_cast<unsigned long long>(releases_disengaged.load()), load);
  fs::remove_all(dir);
}
BENCHMARK(BM_EnableReleaseToHoldOnTheWire)
    ->ArgName("frame_slowed_ms")
    ->Arg(0)
    ->Arg(50)
    ->Arg(200)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// Hold-to-run on an OpenXR controller: Monado (XR_RUNTIME_JSON, its null compositor) on its
// remote driver; the right Index controller's trigger pressed for 15-45 ms, then released, 200
// times at random moments independent of the frames, every frame slowed by `frame_ms`. A
// release's time is when its state's write to the driver's socket returned; its latency runs to
// the first RAPID command on the wire after it (its 'H'), as BM_EnableReleaseToHoldOnTheWire
// measures the key. The path: the driver's socket thread, the enable-input thread's 1 kHz
// xrSyncActions, RobotLoop::setEnable's hold on that thread. (A target the pose loop sent between
// the release and its hold would be taken for the hold: the figure could only read lower.)
void BM_ControllerReleaseToHoldOnTheWire(benchmark::State& state) {
  const int frame_ms = static_cast<int>(state.range(0));
  constexpr int kReleases = 200;
  const char* runtime = std::getenv("XR_RUNTIME_JSON");
  if (!runtime || !fs::exists(runtime)) {
    state.SkipWithError("needs an OpenXR runtime: XR_RUNTIME_JSON=<Monado's manifest>");
    return;
  }
  ::setenv("XRT_COMPOSITOR_NULL", "1", 0);
  const fs::path dir =
      fs::temp_directory_path() / ("periscope_bench_controller_to_wire_" +
                                   std::to_string(::getpid()) + "_" + std::to_string(frame_ms));
  fs::remove_all(dir);
  test::MonadoRemote remote(dir / "config");
  auto loaded = app::loadAppConfig(
      std::nullopt,
      {"display.mode=openxr", "display.openxr_resolution_scale=0.5", "audio.enabled=false",
       "run.hud=false", "safety.enable=\"hold-to-run\"", "pose.source=synthetic",
       // Frames slowed to 200 ms on purpose: not a video stall here.
       "safety.hold_on_video_stall_ms=2000", "run.seconds=300", "run.estop_socket=off",
       "telemetry.format=\"csv\"",  // the holds are read from commands.csv
       "telemetry.directory=\"" + dir.string() + "\""});
  if (!loaded) {
    state.SkipWithError(loaded.error().message.c_str());
    return;
  }
  const double load = loadAverage1Min();
  std::atomic<bool> engaged{false}, done{false};
  std::atomic<std::uint64_t> releases_disengaged{0}, frames{0};
  std::vector<core::TimestampNs> release_ns;
  std::vector<double> frame_interval_ms;
  core::TimestampNs last_frame_ns = 0;
  int frames_after = 0;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, app::run::RunControl& c) {
    releases_disengaged = c.robotStatus().enable_releases;
    engaged = c.robotStatus().engaged;
    ++frames;
    const core::TimestampNs now = Clock::nowNs();
    if (engaged && !done && last_frame_ns != 0)
      frame_interval_ms.push_back(core::nsToMs(now - last_frame_ns));
    last_frame_ns = now;
    if (done && ++frames_after > 3) c.quit();
    if (frame_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(frame_ms));
  };
  std::string why_not;
  std::thread holder([&] {
    why_not = pressAndRelease(remote, kReleases, frame_ms, engaged, release_ns);
    done = true;
  });
  std::optional<core::Result<app::run::RunSummary>> summary;
  for (auto _ : state) summary = app::run::runPeriscope(loaded->config, hooks);
  done = true;
  holder.join();
  if (!*summary) {
    state.SkipWithError(summary->error().message.c_str());
    return;
  }
  if (!why_not.empty()) {
    state.SkipWithError(why_not.c_str());
    return;
  }
  const auto sends = commandSendTimes(dir / "commands.csv");
  if (sends.empty()) {
    state.SkipWithError("no command in commands.csv: nothing to time (telemetry.format?)");
    return;
  }
  std::vector<double> latency_ms;
  for (const auto t : release_ns) {
    const auto it = std::lower_bound(sends.begin(), sends.end(), t);
    if (it != sends.end()) latency_ms.push_back(core::nsToMs(*it - t));
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  std::sort(frame_interval_ms.begin(), frame_interval_ms.end());
  state.counters["frame_ms_p50"] = percentile(frame_interval_ms, 0.5);
  state.counters["release_to_wire_p50_ms"] = percentile(latency_ms, 0.5);
  state.counters["release_to_wire_p99_ms"] = percentile(latency_ms, 0.99);
  state.counters["release_to_wire_max_ms"] = latency_ms.empty() ? 0.0 : latency_ms.back();
  state.counters["goal_release_to_wire_p99_ms"] = 5.0;
  state.counters["releases"] = static_cast<double>(release_ns.size());
  state.counters["releases_disengaged"] = static_cast<double>(releases_disengaged.load());
  state.counters["holds_on_wire"] = static_cast<double>(latency_ms.size());
  state.counters["load_avg_1min"] = load;
  std::printf(
      "frame %.1f ms (slowed by %d ms): controller release -> hold on the wire p50 %.2f ms, p99 "
      "%.2f ms, max %.2f ms; %zu releases, %llu disengaged; load average %.1f\n",
      percentile(frame_interval_ms, 0.5), frame_ms, percentile(latency_ms, 0.5),
      percentile(latency_ms, 0.99), latency_ms.empty() ? 0.0 : latency_ms.back(), release_ns.size(),
      static_cast<unsigned long long>(releases_disengaged.load()), load);
  fs::remove_all(dir);
}
BENCHMARK(BM_ControllerReleaseToHoldOnTheWire)
    ->ArgName("frame_slowed_ms")
    ->Arg(0)
    ->Arg(50)
    ->Arg(200)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

#endif  // PERISCOPE_WITH_X11

// `periscope run` in robot.mode = egm, rendering headless, answers an independent robot-side
// emulator (ABB's egm.proto through protobuf, not Periscope's codec) at 250 Hz for 10 s
// (PERISCOPE_EGM_BENCH_S overrides). Each message's reply time is measured at the emulator,
// send to receipt, so it includes the emulator's own scheduling; range(0) = 1 runs the
// emulator at SCHED_FIFO 30 as a real IRC5's controller is (a machine of its own), 0 at normal
// priority. Unanswered: no reply within 100 ms; late: a reply after the next 4 ms cycle began.
void BM_EgmRunReply250Hz(benchmark::State& state) {
  const bool emulator_fifo = state.range(0) != 0;
  const char* env = std::getenv("PERISCOPE_EGM_BENCH_S");
  const double seconds = env ? std::max(1.0, std::atof(env)) : 10.0;
  const int messages = static_cast<int>(seconds * 250.0);
  const int port = test::freeLoopbackPort(SOCK_DGRAM);
  auto loaded = app::loadAppConfig(
      std::nullopt,
      {"display.mode=headless", "display.window_width_px=960", "display.window_height_px=540",
       "audio.enabled=false", "telemetry.enabled=false", "robot.mode=egm",
       "robot.address=\"127.0.0.1\"", "robot.egm_port=" + std::to_string(port),
       "robot.egm_robot_address=\"127.0.0.1\"", "robot.egm_realtime_priority=20",
       "run.estop_socket=off", "run.seconds=" + std::to_string(seconds + 40.0)});
  if (!loaded) {
    state.SkipWithError(loaded.error().message.c_str());
    return;
  }
  const double load = loadAverage1Min();
  std::atomic<bool> rendering{false}, done{false};
  bool engaged = false;  // render thread
  std::atomic<int> sent_atomic{0};
  std::atomic<std::uint64_t> frames{0};
  core::TimestampNs emulation_start_ns = 0, emulation_end_ns = 0;
  std::uint64_t frames_at_start = 0, frames_at_end = 0;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord& rec, app::run::RunControl& c) {
    if (rec.display_index > 3) rendering = true;
    // Engaged once the robot's feedback is in (a real arm starts held), as an operator holding
    // the enable (hold-to-run): the replies then carry head-driven targets, not only the hold.
    if (!engaged && sent_atomic > 50) {
      c.command(teleop::OperatorCommand::kEnableHold);
      engaged = true;
    }
    ++frames;
    if (done) c.quit();
  };
  int sent = 0, answered = 0, unanswered = 0, late = 0, behind = 0;  // robot thread
  bool fifo_granted = false;
  std::vector<double> reply_ms;
  reply_ms.reserve(static_cast<std::size_t>(messages));
  std::thread robot([&] {
    if (emulator_fifo) {
      sched_param sp{};
      sp.sched_priority = 30;
      fifo_granted = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    }
    test::EgmRobotEmulator emulator(port);
    const auto give_up = Clock::nowNs() + 30 * core::kNsPerS;
    while (!rendering && !done && Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // past start-up
    emulation_start_ns = Clock::nowNs();
    frames_at_start = frames;
    auto tick = emulation_start_ns;
    for (int i = 0; i < messages && rendering && !done; ++i) {  // the run may have failed
      const auto t0 = emulator.send(i);
      sent_atomic = ++sent;
      const bool got = emulator.awaitReply(t0 + 100 * core::kNsPerMs);
      const auto t1 = Clock::nowNs();
      if (got) {
        ++answered;
        reply_ms.push_back(core::nsToMs(t1 - t0));
        if (t1 > tick + 4 * core::kNsPerMs) ++late;
      } else {
        ++unanswered;
      }
      emulator.drain();
      tick += 4 * core::kNsPerMs;
      if (Clock::nowNs() > tick + 4 * core::kNsPerMs) {  // a whole cycle behind: start afresh
        ++behind;
        tick = Clock::nowNs();
      }
      Clock::sleepUntilNs(tick);
    }
    emulation_end_ns = Clock::nowNs();
    frames_at_end = frames;
    done = true;
  });
  std::optional<core::Result<app::run::RunSummary>> summary;
  for (auto _ : state) summary = app::run::runPeriscope(loaded->config, hooks);
  done = true;
  robot.join();
  if (!*summary) {
    state.SkipWithError(summary->error().message.c_str());
    return;
  }
  std::sort(reply_ms.begin(), reply_ms.end());
  const double emulated_s = core::nsToS(emulation_end_ns - emulation_start_ns);
  const std::string& status = (*summary)->robot_status;
  state.counters["messages"] = sent;
  state.counters["answered"] = answered;
  state.counters["unanswered"] = unanswered;
  state.counters["late_replies"] = late;
  state.counters["emulator_fell_behind"] = behind;
  state.counters["reply_p50_ms"] = percentile(reply_ms, 0.5);
  state.counters["reply_p99_ms"] = percentile(reply_ms, 0.99);
  state.counters["reply_max_ms"] = reply_ms.empty() ? 0.0 : reply_ms.back();
  state.counters["goal_reply_p99_ms"] = 1.0;
  state.counters["goal_unanswered"] = 0;
  state.counters["emulator_fifo"] = fifo_granted ? 1.0 : 0.0;
  state.counters["render_fps"] =
      emulated_s > 0 ? static_cast<double>(frames_at_end - frames_at_start) / emulated_s : 0.0;
  state.counters["load_avg_1min"] = load;
  std::printf(
      "EGM 250 Hz, %.1f s, emulator %s: %d of %d answered (%d unanswered, %d late), reply "
      "p50 %.3f ms p99 %.3f ms max %.2f ms; rendering %.1f fps; load average %.1f\n  %s\n",
      emulated_s, fifo_granted ? "SCHED_FIFO" : "normal priority", answered, sent, unanswered, late,
      percentile(reply_ms, 0.5), percentile(reply_ms, 0.99),
      reply_ms.empty() ? 0.0 : reply_ms.back(), state.counters["render_fps"].value, load,
      status.c_str());
}
BENCHMARK(BM_EgmRunReply250Hz)
    ->ArgName("emulator_fifo")
    ->Arg(0)
    ->Arg(1)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
