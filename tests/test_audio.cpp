// tests/test_audio.cpp — audio: chain, high-pass response, drift loop, delay estimate, WAV, JACK
// streams.
#include <gtest/gtest.h>
#include <sndfile.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <numbers>
#include <thread>
#include <vector>

#include "audio/audio_config.h"
#include "audio/biquad.h"
#include "audio/chain.h"
#include "audio/clock_bridge.h"
#include "audio/delay_estimate.h"
#include "audio/devices.h"
#include "audio/jack_patch.h"
#include "audio/passthrough.h"
#include "audio/round_trip.h"
#include "audio/spsc_ring.h"
#include "audio/src/failure_reports.h"
#include "audio/src/latency_search.h"
#include "audio/supervisor.h"
#include "audio/wav_process.h"
#include "jack_test_server.h"
#include "test_support.h"

// Counts heap allocations (C and C++: operator new and libsamplerate both end in malloc), so
// the callback code paths can be shown not to allocate. glibc exports its allocator as
// __libc_malloc & co.
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}

namespace periscope::audio {
namespace {

constexpr double kRate = 48000.0;
constexpr double kPi = std::numbers::pi;

std::vector<float> stereoSine(double freq_hz, double amp_l, double amp_r, std::size_t frames) {
  std::vector<float> x(frames * 2);
  for (std::size_t i = 0; i < frames; ++i) {
    const double s = std::sin(2 * kPi * freq_hz * static_cast<double>(i) / kRate);
    x[2 * i] = static_cast<float>(amp_l * s);
    x[2 * i + 1] = static_cast<float>(amp_r * s);
  }
  return x;
}

double rmsDb(const std::vector<float>& x, int ch, std::size_t from_frame) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = from_frame; i < x.size() / 2; ++i, ++n)
    sum += double(x[2 * i + ch]) * x[2 * i + ch];
  return 10 * std::log10(sum / static_cast<double>(n));
}

// ---- high-pass and chain --------------------------------------------------------------------

TEST(HighPass, DesignMatchesButterworthAt20_100_1000Hz) {
  const auto c = butterworthHighPass(100.0, kRate);
  for (double f : {20.0, 100.0, 1000.0})
    EXPECT_NEAR(magnitudeDb(c, f, kRate), butterworthHighPassTargetDb(100.0, f), 0.5) << f << " Hz";
  EXPECT_NEAR(butterworthHighPassTargetDb(100.0, 100.0), -3.0103, 1e-3);
  EXPECT_NEAR(butterworthHighPassTargetDb(100.0, 20.0), -27.96, 0.01);
}

TEST(HighPass, ChainResponseMeasuredWithSinesWithinHalfDb) {
  for (double f : {20.0, 100.0, 1000.0}) {
    ChainSettings s;  // defaults: high-pass on at 100 Hz, unity gain
    ProcessingChain chain(s);
    const std::size_t frames = static_cast<std::size_t>(kRate * 2);  // 2 s, 40 periods at 20 Hz
    auto x = stereoSine(f, 0.5, 0.5, frames);
    auto in = x;
    for (std::size_t i = 0; i < frames; i += 64)
      chain.process(x.data() + 2 * i, std::min<std::size_t>(64, frames - i));
    // Skip the first second (filter settling), compare output to input level.
    const std::size_t from = static_cast<std::size_t>(kRate);
    const double gain_db = rmsDb(x, 0, from) - rmsDb(in, 0, from);
    EXPECT_NEAR(gain_db, butterworthHighPassTargetDb(100.0, f), 0.5) << f << " Hz";
    EXPECT_NEAR(rmsDb(x, 1, from) - rmsDb(in, 1, from), gain_db, 1e-3) << "channels differ";
  }
}

TEST(Chain, SwapMonoGainMuteAndMeters) {
  ChainSettings s;
  s.highpass_enabled = false;
  ProcessingChain chain(s);
  std::vector<float> x{0.5f, -0.25f, 0.5f, -0.25f};
  chain.process(x.data(), 2);
  EXPECT_FLOAT_EQ(x[0], 0.5f);
  EXPECT_FLOAT_EQ(x[1], -0.25f);
  EXPECT_NEAR(chain.meters().peak_left_db, 20 * std::log10(0.5), 1e-4);
  EXPECT_NEAR(chain.meters().peak_right_db, 20 * std::log10(0.25), 1e-4);

  chain.setSwap(true);
  x = {0.5f, -0.25f};
  chain.process(x.data(), 1);
  EXPECT_FLOAT_EQ(x[0], -0.25f);
  EXPECT_FLOAT_EQ(x[1], 0.5f);

  chain.setSwap(false);
  chain.setMono(true);
  x = {0.5f, -0.25f};
  chain.process(x.data(), 1);
  EXPECT_FLOAT_EQ(x[0], 0.125f);
  EXPECT_FLOAT_EQ(x[1], 0.125f);

  chain.setMono(false);
  chain.setGainDb(-6.0206);
  x = {0.5f, -0.5f};
  chain.process(x.data(), 1);
  EXPECT_NEAR(x[0], 0.25f, 1e-5);
  EXPECT_NEAR(x[1], -0.25f, 1e-5);

  chain.setMute(true);
  x = {0.5f, -0.5f};
  chain.process(x.data(), 1);
  EXPECT_EQ(x[0], 0.0f);
  EXPECT_EQ(chain.meters().peak_left_db, -120.0f);
}

std::unique_ptr<int> alloc_probe;  // keeps the probe allocation from being optimised away

TEST(Callbacks, ChainAndBridgeDoNotAllocate) {
  ProcessingChain chain(ChainSettings{});
  AudioConfig c;
  auto bridge = ClockBridge::create(c.bridgeSettings(kRate, kRate));
  ASSERT_TRUE(bridge.ok());
  auto x = stereoSine(440.0, 0.3, 0.3, 128);
  std::vector<float> out(256);
  core::TimestampNs t = 0;
  const std::uint64_t probe_before = g_allocations.load();
  alloc_probe = std::make_unique<int>(1);  // the counter itself works
  ASSERT_GT(g_allocations.load(), probe_before);
  const std::uint64_t before = g_allocations.load();
  for (int i = 0; i < 2000; ++i) {  // through filling, lock and steady state
    chain.process(x.data(), 128);
    (*bridge)->push(x.data(), 128, t);
    (*bridge)->pull(out.data(), 128, t + 1'000'000);
    (void)chain.meters();
    (void)(*bridge)->status();
    t += 2'666'667;
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
}

// ---- ring and drift loop ------------------------------------------------------------------

TEST(SpscFrameRing, WrapsAroundAndReportsShortWrites) {
  SpscFrameRing ring(8);
  std::vector<float> a(12), b(12);
  for (int i = 0; i < 12; ++i) a[i] = static_cast<float>(i);
  EXPECT_EQ(ring.write(a.data(), 6), 6u);
  EXPECT_EQ(ring.read(b.data(), 4), 4u);
  EXPECT_EQ(ring.write(a.data(), 6), 6u);  // wraps
  EXPECT_EQ(ring.write(a.data(), 6), 0u);  // full: 8 frames held
  EXPECT_EQ(ring.fill(), 8u);
  EXPECT_EQ(ring.read(b.data(), 6), 6u);
  EXPECT_EQ(b[0], 8.0f);  // frame 4 of the first write
  EXPECT_EQ(b[4], 0.0f);  // frame 0 of the second write, across the wrap
  EXPECT_EQ(b[11], 7.0f);
  EXPECT_EQ(ring.discard(10), 2u);
  EXPECT_EQ(ring.fill(), 0u);
}

struct DriftRun {
  double min_fill = 1e9, max_fill = -1e9;  // after lock
  double mean_ratio = 0;                   // over the last minute
  ClockBridgeStatus status;
  double target = 0;
};

// Producer blocks of 64 frames on a clock `ppm` off; consumer blocks of 128 on the nominal
// clock; simulated time, so 10 minutes take seconds. Each callback's timestamp carries up to
// +-0.25 ms of scheduling jitter (deterministic), as real callbacks do.
DriftRun simulateDrift(double ppm, double minutes) {
  AudioConfig c;
  c.bridge_target_ms = 5.0;  // the band below is stated for a 240-frame target
  auto settings = c.bridgeSettings(kRate, kRate);
  auto bridge = ClockBridge::create(settings);
  EXPECT_TRUE(bridge.ok());
  DriftRun run;
  run.target = static_cast<double>(settings.target_fill_frames);
  const double in_period_s = 64.0 / (kRate * (1.0 + ppm * 1e-6));
  const double out_period_s = 128.0 / kRate;
  std::vector<float> in(64 * 2), out(128 * 2);
  std::size_t phase = 0;
  std::uint32_t lcg = 12345;
  const auto jitter_s = [&lcg] {
    lcg = lcg * 1664525u + 1013904223u;
    return (static_cast<double>(lcg >> 8) / 16777216.0 - 0.5) * 0.5e-3;
  };
  double t_in = 0.0, t_out = 0.0005;  // arbitrary phase between the two clocks
  const double end_s = minutes * 60.0;
  const double settled_s = 30.0;  // wide lock (4 s) then narrow-loop settling
  double ratio_sum = 0;
  std::size_t ratio_n = 0;
  while (t_out < end_s) {
    if (t_in <= t_out) {
      for (std::size_t i = 0; i < 64; ++i, ++phase) {
        const float v = static_cast<float>(0.3 * std::sin(2 * kPi * 440.0 * double(phase) / kRate));
        in[2 * i] = v;
        in[2 * i + 1] = -v;
      }
      (*bridge)->push(in.data(), 64, core::sToNs(t_in + jitter_s()));
      t_in += in_period_s;
    } else {
      (*bridge)->pull(out.data(), 128, core::sToNs(t_out + jitter_s()));
      if (t_out > settled_s) {
        const auto st = (*bridge)->status();
        run.min_fill = std::min(run.min_fill, st.fill_frames);
        run.max_fill = std::max(run.max_fill, st.fill_frames);
        if (t_out > end_s - 60.0) {
          ratio_sum += st.ratio;
          ++ratio_n;
        }
      }
      t_out += out_period_s;
    }
  }
  run.status = (*bridge)->status();
  run.mean_ratio = ratio_sum / static_cast<double>(std::max<std::size_t>(ratio_n, 1));
  return run;
}

TEST(ClockBridge, TracksPlusMinus200ppmForTenMinutesWithoutUnderruns) {
  for (double ppm : {200.0, -200.0}) {
    const DriftRun r = simulateDrift(ppm, 10.0);
    // Stated band after lock: target +- 16 frames (one third of a millisecond).
    EXPECT_GT(r.min_fill, r.target - 16) << ppm << " ppm";
    EXPECT_LT(r.max_fill, r.target + 16) << ppm << " ppm";
    EXPECT_EQ(r.status.underrun_count, 0u) << ppm << " ppm";
    EXPECT_EQ(r.status.overrun_count, 0u) << ppm << " ppm";
    EXPECT_EQ(r.status.resync_count, 0u) << ppm << " ppm";
    EXPECT_TRUE(r.status.locked);
    // The ratio settles on the clock difference.
    EXPECT_NEAR((r.mean_ratio - 1.0) * 1e6, ppm, 5.0) << ppm << " ppm";
    std::printf("%+.0f ppm: fill after lock %.1f..%.1f (target %.0f), ratio %+.1f ppm\n", ppm,
                r.min_fill, r.max_fill, r.target, (r.mean_ratio - 1.0) * 1e6);
  }
}

TEST(ClockBridge, LargeErrorIsAHardResync) {
  AudioConfig c;
  c.bridge_target_ms = 5.0;
  auto bridge = ClockBridge::create(c.bridgeSettings(kRate, kRate));
  ASSERT_TRUE(bridge.ok());
  std::vector<float> block(64 * 2, 0.1f), out(64 * 2);
  core::TimestampNs t = 0;
  for (int i = 0; i < 10; ++i) (*bridge)->push(block.data(), 64, t);  // 640 frames: fills
  (*bridge)->pull(out.data(), 64, t);  // reaches the target: playing from now
  for (int i = 0; i < 40; ++i) (*bridge)->push(block.data(), 64, t);  // +2560: far too full
  (*bridge)->pull(out.data(), 64, t);
  EXPECT_EQ((*bridge)->status().resync_count, 1u);
  (*bridge)->pull(out.data(), 64, t);
  // Re-centred: from ~2800 frames to the 240-frame target less what the pulls took.
  EXPECT_NEAR((*bridge)->status().fill_frames, 240.0, 100.0);
}

TEST(ClockBridge, RejectsATargetTheRingCannotHold) {
  ClockBridgeSettings s;
  s.target_fill_frames = 5000;
  s.capacity_frames = 8192;
  auto bridge = ClockBridge::create(s);
  ASSERT_FALSE(bridge.ok());
  EXPECT_NE(bridge.error().message.find("target fill 5000"), std::string::npos);
}

TEST(ClockBridge, ANewTargetIsAppliedByThePullAsARefillNotAResync) {
  AudioConfig c;
  c.bridge_target_ms = 2.0;  // 96 frames
  auto bridge = ClockBridge::create(c.bridgeSettings(kRate, kRate));
  ASSERT_TRUE(bridge.ok());
  auto& b = **bridge;
  std::vector<float> block(64 * 2, 0.1f), out(64 * 2);
  core::TimestampNs t = 0;
  const auto cycle = [&] {  // one 64-frame period: push, then pull, as in one JACK cycle
    b.push(block.data(), 64, t);
    b.pull(out.data(), 64, t);
    t += 1'333'333;
  };
  for (int i = 0; i < 20; ++i) cycle();
  EXPECT_TRUE(b.status().playing);
  EXPECT_EQ(b.status().target_fill_frames, 96u);
  b.setTargetFillFrames(480);  // 10 ms: the ring must refill, output silent meanwhile
  EXPECT_EQ(b.status().target_fill_frames, 96u) << "applied by the consumer, not the caller";
  cycle();
  EXPECT_EQ(b.status().target_fill_frames, 480u);
  EXPECT_FALSE(b.status().playing);
  EXPECT_EQ(out[0], 0.0f);
  // The producer runs ahead (as a faster input clock would) until the new target is reached.
  for (int i = 0; i < 4; ++i) b.push(block.data(), 64, t);  // ~160 + 256 frames
  for (int i = 0; i < 20; ++i) cycle();
  EXPECT_TRUE(b.status().playing);
  EXPECT_NEAR(b.status().fill_frames, 480.0, 100.0) << "held at the new target, not the old 96";
  b.setTargetFillFrames(1'000'000);  // clamped to half the ring
  cycle();
  EXPECT_EQ(b.status().target_fill_frames, b.capacityFrames() / 2);
  EXPECT_EQ(b.status().resync_count, 0u) << "a retarget is not a resync";
  EXPECT_EQ(b.status().underrun_count, 0u);
}

// ---- auto latency search ------------------------------------------------------------------

TEST(LatencySearch, KeepsTheFirstCleanCandidateFromLowToHigh) {
  const std::vector<double> ladder{1.0, 2.0, 3.0, 5.0};
  std::vector<double> tried;
  const auto r = searchLowestClean(ladder, 10, [&](double ms) {
    tried.push_back(ms);
    LatencyTrial t;
    t.ran = true;
    t.underruns = ms < 3.0 ? 2 : 0;
    return t;
  });
  EXPECT_TRUE(r.clean);
  EXPECT_EQ(r.chosen, 2u);
  EXPECT_EQ(r.tried, 3u);
  EXPECT_EQ(tried, (std::vector<double>{1.0, 2.0, 3.0})) << "stops at the first clean one";
  EXPECT_EQ(r.summary,
            "1.00 ms: 2 underruns, 0 overruns, 2.00 ms: 2 underruns, 0 overruns, "
            "3.00 ms: clean");
}

TEST(LatencySearch, NothingCleanWithinTheBoundFallsBackToTheHighest) {
  const std::vector<double> ladder{1.0, 2.0, 3.0, 5.0, 8.0};
  int calls = 0;
  const auto r = searchLowestClean(ladder, 2, [&](double) {
    ++calls;
    LatencyTrial t;
    t.ran = true;
    t.overruns = 1;
    return t;
  });
  EXPECT_EQ(calls, 2) << "bounded by max_trials";
  EXPECT_FALSE(r.clean);
  EXPECT_EQ(r.chosen, 4u);
  // A stream that delivered no callbacks is not clean even with zero counts.
  const auto stalled = searchLowestClean(ladder, 1, [](double) { return LatencyTrial{}; });
  EXPECT_FALSE(stalled.clean);
  EXPECT_NE(stalled.summary.find("no callbacks"), std::string::npos);
}

TEST(LatencySearch, LaddersStartAtTheFloorAndRiseToTheirTop) {
  const auto bridge = bridgeLadderMs(128.0, kRate, kAutoBridgeMaxMs);  // 64 + 64 frames
  ASSERT_FALSE(bridge.empty());
  EXPECT_NEAR(bridge.front(), 2.6667, 1e-3);
  EXPECT_EQ(bridge.back(), kAutoBridgeMaxMs);
  EXPECT_TRUE(std::is_sorted(bridge.begin(), bridge.end()));
  EXPECT_EQ(bridge[1], 3.0);
  const auto device = deviceLadderMs(8.7, 34.8);
  EXPECT_EQ(device.front(), 2.0);
  EXPECT_LE(device.back(), 34.8);
  EXPECT_NE(std::find(device.begin(), device.end(), 8.7), device.end());
  EXPECT_TRUE(std::is_sorted(device.begin(), device.end()));
}

// ---- delay estimate -----------------------------------------------------------------------

TEST(DelayEstimate, FindsAFractionalDelayToATenthOfASample) {
  TestSignalSettings sig;
  const auto ref = testSignal(sig, 0);
  for (double delay : {0.0, 123.4, 1000.75}) {
    std::vector<float> rec(ref.size() + 2000);
    for (std::size_t i = 0; i < rec.size(); ++i)
      rec[i] = static_cast<float>(0.7 * testSignalSample(sig, 0, static_cast<double>(i), delay));
    const auto est = estimateDelay(ref, rec, 2000, kRate);
    EXPECT_TRUE(est.found);
    EXPECT_NEAR(est.delay_frames, delay, 0.1) << delay;
    EXPECT_GT(est.peak_to_sidelobe, 3.0);
  }
}

TEST(DelayEstimate, SilenceAndTheOtherChannelAreNotFound) {
  TestSignalSettings sig;
  const auto left = testSignal(sig, 0);
  const auto right = testSignal(sig, 1);
  std::vector<float> rec(left.size() + 500, 0.0f);
  EXPECT_FALSE(estimateDelay(left, rec, 500, kRate).found);
  std::copy(right.begin(), right.end(), rec.begin() + 200);
  EXPECT_FALSE(estimateDelay(left, rec, 500, kRate).found);
  EXPECT_TRUE(estimateDelay(right, rec, 500, kRate).found);
}

// ---- offline WAV --------------------------------------------------------------------------

TEST(WavProcess, RunsTheChainOfflineWithSwapAndHighPass) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("periscope_audio_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  // Left: 1 kHz at 0.5; right: 20 Hz rumble at 0.5.
  const std::size_t frames = 48000;
  std::vector<float> x(frames * 2);
  for (std::size_t i = 0; i < frames; ++i) {
    x[2 * i] = static_cast<float>(0.5 * std::sin(2 * kPi * 1000.0 * double(i) / kRate));
    x[2 * i + 1] = static_cast<float>(0.5 * std::sin(2 * kPi * 20.0 * double(i) / kRate));
  }
  ASSERT_TRUE(writeStereoWav(dir / "in.wav", x.data(), frames, kRate).ok());
  ChainSettings s;
  s.swap_channels = true;
  auto report = processWavFile(dir / "in.wav", dir / "out.wav", s);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->frames, frames);

  SF_INFO info{};
  SNDFILE* f = sf_open((dir / "out.wav").c_str(), SFM_READ, &info);
  ASSERT_NE(f, nullptr);
  std::vector<float> y(frames * 2);
  EXPECT_EQ(sf_readf_float(f, y.data(), frames), static_cast<sf_count_t>(frames));
  sf_close(f);
  EXPECT_EQ(info.samplerate, 48000);
  // Swapped: the 1 kHz tone is now on the right, untouched; the rumble on the left, -28 dB.
  EXPECT_NEAR(rmsDb(y, 1, 24000), rmsDb(x, 0, 24000), 0.1);
  EXPECT_NEAR(rmsDb(y, 0, 24000) - rmsDb(x, 1, 24000), butterworthHighPassTargetDb(100, 20), 0.5);

  auto missing = processWavFile(dir / "nope.wav", dir / "out2.wav", s);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nope.wav"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// ---- real streams on a private JACK dummy server -----------------------------------------

AudioConfig jackConfig(const std::string& client) {
  AudioConfig c;
  c.host_api = HostApi::kJack;
  c.jack_client_name = client;
  return c;
}

// Test processes run side by side (ctest -j): several private servers at once, each under its
// own name, each taking clients; the last one started is the process's default.
TEST(JackTestServer, SeveralAtOnceEachTakeClientsUnderTheirOwnName) {
  testing::JackDummyServer a, b, c;
  for (const auto* s : {&a, &b, &c}) {
    ASSERT_TRUE(s->ready()) << s->error();
    jack_status_t st{};
    jack_client_t* client = jack_client_open(
        "psname", JackOptions(JackNoStartServer | JackServerName), &st, s->name().c_str());
    ASSERT_NE(client, nullptr) << "no client on " << s->name() << " (status " << st << ")";
    jack_client_close(client);
  }
  EXPECT_NE(a.name(), b.name());
  EXPECT_NE(b.name(), c.name());
  EXPECT_EQ(std::string(std::getenv("JACK_DEFAULT_SERVER")), c.name());
  b.stop();  // one going away leaves the others serving
  jack_client_t* client = jack_client_open("psafter", JackNoStartServer, nullptr);
  ASSERT_NE(client, nullptr) << "the default server stopped with another";
  jack_client_close(client);
}

TEST(JackStreams, ListsTheDummyServersSystemDevice) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  auto devices = listDevices(HostApi::kJack, "pslist");
  ASSERT_TRUE(devices.ok()) << devices.error().message;
  ASSERT_FALSE(devices->empty());
  EXPECT_EQ((*devices)[0].name, "system");
  EXPECT_EQ((*devices)[0].max_input_channels, 2);
  EXPECT_NE(formatDeviceTable(*devices).find("system"), std::string::npos);
}

TEST(JackStreams, DuplexRoundTripMeasuredThroughAJackLoopback) {
  testing::JackDummyServer server(64);
  ASSERT_TRUE(server.ready()) << server.error();
  auto c = jackConfig("psrt");
  auto patch = JackPatchbay::open("psrt_patch");
  ASSERT_TRUE(patch.ok()) << patch.error().message;
  RoundTripOptions opt;
  opt.after_start = [&] { return (*patch)->loopPortAudioClient("psrt"); };
  auto r = measureRoundTrip(c, opt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->channelsMapped());
  EXPECT_EQ(r->frames_per_callback, 64);
  // A JACK feedback connection delays by whole periods: the delay is an exact multiple of 64.
  EXPECT_NEAR(std::fmod(r->left.delay_frames + 0.5, 64.0) - 0.5, 0.0, 0.05) << r->left.delay_frames;
  EXPECT_NEAR(r->left.delay_frames, r->right.delay_frames, 0.05);
  EXPECT_GE(r->left.delay_frames, 64.0);
  std::printf("round trip %.2f frames = %.3f ms\n", r->left.delay_frames, r->delayMs());
}

// Drives a running passthrough from outside, as a microphone and ears would: returns the
// JACK client's recording of the passthrough's output.
struct ChainRun {
  DelayEstimate left, right, left_in_right, left_in_left;
};

ChainRun runThroughPassthrough(const AudioConfig& c) {
  ChainRun out;
  auto p = openPassthrough(c);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  if (!p.ok()) return out;
  TestSignalSettings sig;
  sig.amplitude = 0.3;
  auto left = testSignal(sig, 0), right = testSignal(sig, 1);
  const std::size_t max_lag = 9600;  // 200 ms
  testing::JackSignalClient ext("psext", left, right, left.size() + max_lag);
  EXPECT_TRUE(ext.ok());
  auto patch = JackPatchbay::open("pspatch");
  EXPECT_TRUE(patch.ok());
  if (!ext.ok() || !patch.ok()) return out;
  auto& pb = **patch;
  const auto ins = pb.ports("^" + c.jack_client_name + "[^:]*:in_");
  const auto outs = pb.ports("^" + c.jack_client_name + "[^:]*:out_");
  EXPECT_EQ(ins.size(), 2u);
  EXPECT_EQ(outs.size(), 2u);
  if (ins.size() != 2 || outs.size() != 2) return out;
  for (int ch = 0; ch < 2; ++ch) {
    for (const auto& sys : pb.ports("^system:capture_")) (void)pb.disconnect(sys, ins[ch]);
    EXPECT_TRUE(pb.connect(ext.portName(true, ch), ins[ch]).ok());
    EXPECT_TRUE(pb.connect(outs[ch], ext.portName(false, ch)).ok());
  }
  // Let a split bridge fill and lock first (at least 1 s of callbacks; slack for a busy box).
  const auto start = core::Clock::nowNs();
  while ((*p)->status().callback_count < 750 && core::Clock::nowNs() - start < core::sToNs(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ext.arm();
  while (!ext.done() && core::Clock::nowNs() - start < core::sToNs(40))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(ext.done()) << "the JACK client stopped recording";
  out.left = estimateDelay(left, ext.recordedLeft(), max_lag, kRate);
  out.right = estimateDelay(right, ext.recordedRight(), max_lag, kRate);
  out.left_in_right = estimateDelay(left, ext.recordedRight(), max_lag, kRate);
  out.left_in_left = out.left;
  const auto st = (*p)->status();
  std::printf("%s: delay %.2f frames, fill %.1f, ratio %.6f, underruns %llu\n",
              st.description.c_str(), out.left.delay_frames, st.fill_frames, st.ratio,
              static_cast<unsigned long long>(st.underrun_count));
  return out;
}

TEST(JackStreams, DuplexPassthroughKeepsLeftOnLeft) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  auto r = runThroughPassthrough(jackConfig("psdx"));
  EXPECT_TRUE(r.left.found);
  EXPECT_TRUE(r.right.found);
  EXPECT_FALSE(r.left_in_right.found);
  // The two channels travel in the same interleaved buffers, so a skew between them can only be
  // whole frames, and half a frame catches every one. Below that is the sub-frame estimate's
  // noise: an underrun of the dummy driver on a loaded machine glitches both recordings at once
  // and each channel's correlation peak moves by its own signal's content (0.051 frames apart
  // with 11 underruns under `ctest -j2`).
  EXPECT_LT(std::abs(r.left.delay_frames - r.right.delay_frames), 0.5)
      << r.left.delay_frames << " vs " << r.right.delay_frames;
}

TEST(JackStreams, SplitPassthroughWithSwapPutsLeftOnRight) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  auto c = jackConfig("pssp");
  c.mode = StreamMode::kSplit;
  c.swap_channels = true;
  auto r = runThroughPassthrough(c);
  EXPECT_TRUE(r.left_in_right.found) << "left should come out on the right";
  EXPECT_FALSE(r.left.found);
}

TEST(JackStreams, AutoBridgeTargetRunsCleanAndIsAtMostTheOldDefault) {
  testing::JackDummyServer server(64);
  ASSERT_TRUE(server.ready()) << server.error();
  auto c = jackConfig("psauto");
  c.mode = StreamMode::kSplit;
  ASSERT_EQ(c.target_latency_ms, 0.0) << "auto is the default";
  ASSERT_EQ(c.bridge_target_ms, 0.0) << "auto is the default";
  auto p = openPassthrough(c);
  ASSERT_TRUE(p.ok()) << p.error().message;
  const PassthroughStatus st = (*p)->status();
  const LatencyChoice& l = st.latency;
  std::printf("auto: %s (probe %.0f ms)\n", l.summary.c_str(), l.probe_ms);
  EXPECT_TRUE(l.device_auto);
  EXPECT_TRUE(l.bridge_auto);
  EXPECT_FALSE(l.stepped_up);
  EXPECT_TRUE(l.clean) << l.summary;
  EXPECT_NEAR(l.device_latency_ms, 64e3 / kRate, 1e-6) << "JACK: the server's period";
  // At least the floor (one 64-frame block each way), at most the 5 ms the default used to be.
  EXPECT_GE(l.bridge_target_ms, 128e3 / kRate - 0.03);
  EXPECT_LE(l.bridge_target_ms, 5.0) << l.summary;
  EXPECT_NE(l.summary.find("JACK period 64 frames"), std::string::npos) << l.summary;
  EXPECT_NE(l.summary.find("clean"), std::string::npos) << l.summary;
  EXPECT_LE(l.probe_ms, c.probe_budget_ms + 3000.0) << "bounded (slack: one window + refill)";
}

TEST(JackStreams, ATooSmallBridgeTargetIsSteppedUpToTheFloor) {
  testing::JackDummyServer server(64);
  ASSERT_TRUE(server.ready()) << server.error();
  auto c = jackConfig("psstep");
  c.mode = StreamMode::kSplit;
  c.bridge_target_ms = 0.5;  // 24 frames: less than one 64-frame block
  auto p = openPassthrough(c);
  ASSERT_TRUE(p.ok()) << p.error().message;
  // Applied by the next pull; wait for it (bounded) rather than for a time.
  const auto start = core::Clock::nowNs();
  while ((*p)->status().latency.bridge_target_ms < 1.0 &&
         core::Clock::nowNs() - start < core::sToNs(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const LatencyChoice l = (*p)->status().latency;
  EXPECT_FALSE(l.bridge_auto);
  EXPECT_TRUE(l.stepped_up);
  EXPECT_NEAR(l.bridge_target_ms, 128e3 / kRate, 0.03);
  EXPECT_NE(l.summary.find("stepped up"), std::string::npos) << l.summary;

  // A target above the floor is taken as configured.
  c.bridge_target_ms = 4.0;
  c.jack_client_name = "psstep4";
  p->reset();  // close the first before opening the second
  auto q = openPassthrough(c);
  ASSERT_TRUE(q.ok()) << q.error().message;
  EXPECT_FALSE((*q)->status().latency.stepped_up);
  EXPECT_NEAR((*q)->status().latency.bridge_target_ms, 4.0, 0.03);
}

TEST(JackStreams, MissingDeviceIsAClearError) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  auto c = jackConfig("psmiss");
  c.input_device = "Blue Yeti";
  auto p = openPassthrough(c);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("audio.input_device = \"Blue Yeti\""), std::string::npos)
      << p.error().message;
  c.input_device = "7";
  p = openPassthrough(c);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("no device with that index"), std::string::npos);
}

TEST(JackStreams, SupervisorRetriesUntilTheServerAppearsAndReportsItsLoss) {
  // No server yet under this name: the supervisor must keep failing politely.
  setenv("JACK_DEFAULT_SERVER", "periscope_test_absent", 1);
  auto c = jackConfig("pssup");
  c.retry_period_ms = 200;
  c.status_period_ms = 50;
  AudioSupervisor sup(c, nullptr);
  const auto waitFor = [&](auto pred) {
    const auto start = core::Clock::nowNs();
    while (!pred(sup.state()) && core::Clock::nowNs() - start < core::sToNs(30))
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return pred(sup.state());
  };
  EXPECT_TRUE(waitFor([](const SupervisorState& s) { return s.failures >= 2; }));
  EXPECT_FALSE(sup.state().running);
  EXPECT_FALSE(sup.state().last_error.empty());

  testing::JackDummyServer server;  // points JACK_DEFAULT_SERVER at itself
  ASSERT_TRUE(server.ready()) << server.error();
  EXPECT_TRUE(waitFor([](const SupervisorState& s) { return s.running; }))
      << sup.state().last_error;

  const auto failures = sup.state().failures;
  server.stop();  // the device vanishes
  EXPECT_TRUE(
      waitFor([&](const SupervisorState& s) { return s.failures > failures && !s.running; }));
  EXPECT_NE(sup.state().last_error.find("audio stream"), std::string::npos)
      << sup.state().last_error;
  // Destroying the supervisor must not hang even though PortAudio's close is stuck.
}

// A missing device is reported once, then at most once a minute while it stays missing; a new
// failure, or the same one after a recovery, is news at once.
TEST(FailureReports, OnceThenAtMostOnceAMinute) {
  FailureReports reports;
  const core::TimestampNs t0 = core::sToNs(1000);
  auto first = reports.onFailure("no device", t0, 2000);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(*first, "no device (retrying every 2000 ms; continuing without sound)");
  int reported = 0;
  for (int s = 2; s < 60; s += 2)  // a retry every 2 s for the rest of the minute: quiet
    if (reports.onFailure("no device", t0 + core::sToNs(s), 2000)) ++reported;
  EXPECT_EQ(reported, 0);
  auto minute = reports.onFailure("no device", t0 + core::sToNs(60), 2000);
  ASSERT_TRUE(minute.has_value());
  EXPECT_EQ(*minute, "still no sound, 30 more failed attempts: no device");
  EXPECT_FALSE(reports.onFailure("no device", t0 + core::sToNs(62), 2000));
  // Another reason is reported at once, and so is the old one after the device came back.
  EXPECT_TRUE(reports.onFailure("stream stopped", t0 + core::sToNs(64), 2000));
  reports.onRecovered();
  EXPECT_TRUE(reports.onFailure("stream stopped", t0 + core::sToNs(66), 2000));
}

// The supervisor itself, with its report clock moved on 10 s per failure: 14 failed opens
// (130 simulated seconds) against a JACK server that does not exist give exactly three warnings.
TEST(JackStreams, SupervisorReportsAMissingDeviceOnceThenOnceAMinute) {
  setenv("JACK_DEFAULT_SERVER", ("periscope_absent_" + std::to_string(getpid())).c_str(), 1);
  setenv("JACK_NO_START_SERVER", "1", 1);
  auto c = jackConfig("psrep");
  c.retry_period_ms = 100;
  const auto saved = spdlog::default_logger();
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1000);
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  spdlog::set_level(spdlog::level::info);
  auto fake_ns = std::make_shared<std::atomic<core::TimestampNs>>(0);
  {
    AudioSupervisor sup(c, nullptr, 1000,
                        [fake_ns] { return fake_ns->fetch_add(core::sToNs(10)); });
    ASSERT_TRUE(
        test::waitUntil([&] { return sup.state().failures >= 14; }, std::chrono::seconds(90)));
  }
  spdlog::set_default_logger(saved);
  const auto failures = fake_ns->load() / core::sToNs(10);  // every failure read the clock once
  std::vector<std::string> audio_warnings;
  for (const auto& line : sink->last_formatted())
    if (line.find("audio: ") != std::string::npos && line.find("warning") != std::string::npos)
      audio_warnings.push_back(line);
  // At 0 s, 60 s and 120 s (and 180 s if the thread got that far before it stopped).
  const std::size_t expected = static_cast<std::size_t>((failures - 1) / 6 + 1);
  ASSERT_EQ(audio_warnings.size(), expected) << failures << " failures";
  ASSERT_GE(expected, 3u);
  EXPECT_NE(audio_warnings[0].find("retrying every 100 ms; continuing without sound"),
            std::string::npos)
      << audio_warnings[0];
  EXPECT_NE(audio_warnings[1].find("still no sound, 6 more failed attempts"), std::string::npos)
      << audio_warnings[1];
  EXPECT_NE(audio_warnings[2].find("still no sound, 6 more failed attempts"), std::string::npos)
      << audio_warnings[2];
}

// ---- the `periscope audio` subcommand ------------------------------------------------------

using test::runPeriscope;

TEST(AudioCommand, OfflineWavListAndMeasureLatencyOnJack) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("periscope_cli_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  auto x = stereoSine(1000.0, 0.5, 0.25, 4800);
  ASSERT_TRUE(writeStereoWav(dir / "in.wav", x.data(), 4800, kRate).ok());
  auto off = runPeriscope("audio --in " + (dir / "in.wav").string() + " --out " +
                          (dir / "out.wav").string());
  EXPECT_EQ(off.exit_code, 0) << off.out;
  EXPECT_NE(off.out.find("4800 frames at 48000 Hz"), std::string::npos) << off.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "out.wav"));
  std::filesystem::remove_all(dir);

  testing::JackDummyServer server;  // the child inherits JACK_DEFAULT_SERVER
  ASSERT_TRUE(server.ready()) << server.error();
  auto list =
      runPeriscope("--set audio.host_api=jack --set audio.jack_client_name=pscli audio --list");
  EXPECT_EQ(list.exit_code, 0) << list.out;
  EXPECT_NE(list.out.find("JACK Audio Connection Kit / system"), std::string::npos) << list.out;
  auto rt = runPeriscope(
      "--set audio.host_api=jack --set audio.jack_client_name=pscli audio --measure-latency "
      "--jack-loopback");
  EXPECT_EQ(rt.exit_code, 0) << rt.out;
  EXPECT_NE(rt.out.find("round trip: 1.333 ms (64.00 frames"), std::string::npos) << rt.out;
  EXPECT_NE(rt.out.find("left on left, right on right"), std::string::npos) << rt.out;
  auto bad = runPeriscope(
      "--set audio.host_api=jack --set audio.input_device=Yeti audio --measure-latency");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("audio.input_device = \"Yeti\""), std::string::npos) << bad.out;
}

// Field `index` (from 0) of a CSV row.
std::string csvField(const std::string& row, int index) {
  std::size_t begin = 0;
  for (int i = 0; i < index && begin != std::string::npos; ++i) {
    begin = row.find(',', begin);
    if (begin != std::string::npos) ++begin;
  }
  if (begin == std::string::npos) return {};
  return row.substr(begin, row.find(',', begin) - begin);
}

TEST(AudioCommand, LivePassthroughWritesAudioCsvWithTheDocumentedColumns) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  const auto dir =
      std::filesystem::temp_directory_path() / ("periscope_live_" + std::to_string(getpid()));
  auto r = runPeriscope(
      "--set audio.host_api=jack --set audio.jack_client_name=pslive "
      "--set audio.mode=split --set audio.status_period_ms=100 "
      "--set telemetry.format=csv --set telemetry.directory=" +
      dir.string() + " audio --seconds 4");  // the auto probe takes its share first
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("latency: device 1.33 ms (auto), bridge target"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(auto); JACK period 64 frames"), std::string::npos) << r.out;
  std::ifstream csv(dir / "audio.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "time_ns,fill_frames,ratio,underrun_count,overrun_count,configured_buffering_ms,"
            "peak_left_db,peak_right_db,measured_latency_ms,stream_playing_flag,"
            "stream_stalled_flag,stream_lost_count,stream_delay_ms");
  int rows = 0;
  while (std::getline(csv, row)) {
    ++rows;
    EXPECT_EQ(csvField(row, 8), "nan") << "nothing was measured: " << row;
    EXPECT_EQ(csvField(row, 12), "nan") << "no network stream: " << row;
  }
  EXPECT_GE(rows, 3) << r.out;  // ~15 at 100 ms once the stream is up
  std::filesystem::remove_all(dir);
}

// --measure-latency with --seconds: the round trip measured through a JACK loopback first, then
// the passthrough, whose audio.csv records that measurement next to the configured buffering.
TEST(AudioCommand, MeasuredLatencyIsRecordedInAudioCsv) {
  testing::JackDummyServer server;
  ASSERT_TRUE(server.ready()) << server.error();
  const auto dir =
      std::filesystem::temp_directory_path() / ("periscope_measured_" + std::to_string(getpid()));
  auto r = runPeriscope(
      "--set audio.host_api=jack --set audio.jack_client_name=psmeas "
      "--set audio.status_period_ms=100 --set telemetry.format=csv --set telemetry.directory=" +
      dir.string() + " audio --measure-latency --jack-loopback --seconds 3");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("round trip: 1.333 ms"), std::string::npos) << r.out;
  std::ifstream csv(dir / "audio.csv");
  std::string header, row;
  std::getline(csv, header);
  int rows = 0;
  while (std::getline(csv, row)) {
    ++rows;
    EXPECT_EQ(csvField(row, 8).substr(0, 5), "1.333") << row;
  }
  EXPECT_GE(rows, 3) << r.out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace periscope::audio
