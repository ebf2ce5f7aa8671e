// bench/bench_audio.cpp — audio: chain and bridge cost per callback; round trips on JACK dummy.
//
// Round trips run on a private `jackd -d dummy` server per period size (tests/jack_test_server.h):
// the device round trip (`--measure-latency` through a JACK loopback) and the passthrough's
// own mic -> ear path, duplex and split, driven by an external JACK client. Counters are in
// frames and ms; wall time for those is just the measurement's duration.
#include <benchmark/benchmark.h>

#include <thread>
#include <vector>

#include "audio/audio_config.h"
#include "audio/chain.h"
#include "audio/clock_bridge.h"
#include "audio/delay_estimate.h"
#include "audio/jack_patch.h"
#include "audio/passthrough.h"
#include "audio/round_trip.h"
#include "jack_test_server.h"

namespace periscope::audio {
namespace {

void BM_ChainPerCallback(benchmark::State& state) {
  const auto frames = static_cast<std::size_t>(state.range(0));
  ProcessingChain chain(ChainSettings{});
  chain.setSwap(true);
  std::vector<float> x(frames * 2);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>((i % 97) * 0.01 - 0.48);
  for (auto _ : state) {
    chain.process(x.data(), frames);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * frames));
}
BENCHMARK(BM_ChainPerCallback)->Arg(64)->Arg(128);

void BM_BridgePushPullPerCallback(benchmark::State& state) {
  const auto frames = static_cast<std::size_t>(state.range(0));
  AudioConfig c;
  auto bridge = ClockBridge::create(c.bridgeSettings(48000, 48000));
  std::vector<float> in(frames * 2, 0.1f), out(frames * 2);
  core::TimestampNs t = 0;
  const auto period = static_cast<core::DurationNs>(1e9 * static_cast<double>(frames) / 48000.0);
  for (int i = 0; i < 8; ++i) (*bridge)->push(in.data(), frames, t);
  for (auto _ : state) {
    (*bridge)->push(in.data(), frames, t);
    (*bridge)->pull(out.data(), frames, t + period / 2);
    t += period;
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_BridgePushPullPerCallback)->Arg(64)->Arg(128);

AudioConfig jackConfig(const std::string& client) {
  AudioConfig c;
  c.host_api = audio::HostApi::kJack;
  c.jack_client_name = client;
  return c;
}

void BM_JackDeviceRoundTrip(benchmark::State& state) {
  const int period = static_cast<int>(state.range(0));
  testing::JackDummyServer server(period);
  if (!server.ready()) {
    state.SkipWithError("jackd -d dummy did not start");
    return;
  }
  auto patch = JackPatchbay::open("bench_patch");
  double frames = 0;
  for (auto _ : state) {
    RoundTripOptions opt;
    opt.after_start = [&] { return (*patch)->loopPortAudioClient("bench_rt"); };
    auto r = measureRoundTrip(jackConfig("bench_rt"), opt);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    frames = r->left.delay_frames;
  }
  state.counters["round_trip_frames"] = frames;
  state.counters["round_trip_ms"] = 1e3 * frames / 48000.0;
  state.counters["goal_ms"] = 1e3 * 2 * period / 48000.0 + 1.0;  // 2 buffers + 1 ms
}
BENCHMARK(BM_JackDeviceRoundTrip)->Arg(64)->Arg(128)->Iterations(1)->Unit(benchmark::kMillisecond);

// Mic -> chain -> ear through the running passthrough: an external JACK client plays the chirp
// into its inputs and records its outputs in the same JACK cycle.
void BM_JackPassthroughPath(benchmark::State& state) {
  const int period = static_cast<int>(state.range(0));
  // 1: split, 5 ms target; 2: 3 ms target; 3: auto target (probed at open)
  const bool split = state.range(1) != 0;
  testing::JackDummyServer server(period);
  if (!server.ready()) {
    state.SkipWithError("jackd -d dummy did not start");
    return;
  }
  auto c = jackConfig("bench_pt");
  c.mode = split ? audio::StreamMode::kSplit : audio::StreamMode::kDuplex;
  if (state.range(1) == 1) c.bridge_target_ms = 5.0;
  if (state.range(1) == 2) c.bridge_target_ms = 3.0;
  c.highpass_enabled = false;  // its phase would shift the correlation peak by a fraction
  double frames = 0;
  for (auto _ : state) {
    auto p = openPassthrough(c);
    if (!p) {
      state.SkipWithError(p.error().message.c_str());
      return;
    }
    TestSignalSettings sig;
    auto left = testSignal(sig, 0), right = testSignal(sig, 1);
    testing::JackSignalClient ext("bench_ext", left, right, left.size() + 9600);
    auto patch = JackPatchbay::open("bench_patch2");
    const auto ins = (*patch)->ports("^bench_pt[^:]*:in_");
    const auto outs = (*patch)->ports("^bench_pt[^:]*:out_");
    for (std::size_t ch = 0; ch < 2 && ch < ins.size() && ch < outs.size(); ++ch) {
      for (const auto& sys : (*patch)->ports("^system:capture_"))
        (void)(*patch)->disconnect(sys, ins[ch]);
      (void)(*patch)->connect(ext.portName(true, static_cast<int>(ch)), ins[ch]);
      (void)(*patch)->connect(outs[ch], ext.portName(false, static_cast<int>(ch)));
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));  // let a split bridge lock
    ext.arm();
    while (!ext.done()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto est = estimateDelay(left, ext.recordedLeft(), 9600, 48000);
    if (!est.found) {
      state.SkipWithError("the test signal did not come through");
      return;
    }
    frames = est.delay_frames;
    if (split) state.counters["bridge_target_ms"] = (*p)->status().latency.bridge_target_ms;
  }
  state.counters["path_frames"] = frames;
  state.counters["path_ms"] = 1e3 * frames / 48000.0;
  state.counters["goal_ms"] = 1e3 * 2 * period / 48000.0 + 1.0;
}
BENCHMARK(BM_JackPassthroughPath)
    ->Args({64, 0})
    ->Args({128, 0})
    ->Args({64, 1})
    ->Args({128, 1})
    ->Args({64, 2})  // a 3 ms target needs a block well under it: 64 frames only
    ->Args({64, 3})
    ->Args({128, 3})
    ->ArgNames({"period", "split"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace periscope::audio
