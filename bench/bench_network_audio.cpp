// bench/bench_network_audio.cpp — part of bench_network: microphone -> ears delay of the robot
// node's audio over loopback (opus, l16) against the local split passthrough, on a private JACK
// dummy server: one chirp every 500 ms, each one's delay found by cross-correlation (exact in
// JACK frames: the player and the recorder share one process cycle).
//
//   PERISCOPE_BENCH_AUDIO_S (10): seconds of chirps per path
//   PERISCOPE_BENCH_AUDIO_JITTER_BUFFER_MS (10): network.audio_jitter_buffer_ms
#include <benchmark/benchmark.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <vector>

#include "audio/delay_estimate.h"
#include "audio/jack_patch.h"
#include "audio/passthrough.h"
#include "core/clock.h"
#include "jack_test_server.h"
#include "loopback_ports.h"
#include "network/microphone_streamer.h"
#include "network/network_audio_source.h"
#include "network/shared_clock.h"

namespace periscope::network {
namespace {

using namespace std::chrono_literals;
constexpr double kRate = 48000.0;
constexpr std::size_t kPeriodFrames = 24000;  // a chirp every 500 ms
constexpr std::size_t kMaxLagFrames = 9600;   // 200 ms

double envValue(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

double percentileOf(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

bool waitUntil(const std::function<bool()>& ok, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until && !ok()) std::this_thread::sleep_for(10ms);
  return ok();
}

audio::AudioConfig jackAudio(const std::string& client) {
  audio::AudioConfig c;
  c.host_api = audio::HostApi::kJack;
  c.jack_client_name = client;
  c.highpass_enabled = false;
  return c;
}

// Plays `chirps` chirps through whatever connects `client`'s in_ ports to its out_ ports;
// returns each chirp's delay in ms (those found).
std::vector<double> measureChirps(const std::string& client, int chirps, std::string& error) {
  audio::TestSignalSettings ts;
  ts.amplitude = 0.3;
  const std::vector<float> chirp_l = audio::testSignal(ts, 0), chirp_r = audio::testSignal(ts, 1);
  std::vector<float> left(kPeriodFrames * static_cast<std::size_t>(chirps)), right(left.size());
  for (int k = 0; k < chirps; ++k) {
    std::copy(chirp_l.begin(), chirp_l.end(), left.begin() + k * kPeriodFrames);
    std::copy(chirp_r.begin(), chirp_r.end(), right.begin() + k * kPeriodFrames);
  }
  testing::JackSignalClient ext("ext_" + client, left, right, left.size() + kMaxLagFrames);
  auto pb = audio::JackPatchbay::open(client + "_patch");
  if (!ext.ok() || !pb) {
    error = "JACK client or patchbay did not open";
    return {};
  }
  std::vector<std::string> ins, outs;
  waitUntil(
      [&] {
        ins = (*pb)->ports("^" + client + "[^:]*:in_");
        outs = (*pb)->ports("^" + client + "[^:]*:out_");
        return ins.size() == 2 && outs.size() == 2;
      },
      10s);
  if (ins.size() != 2 || outs.size() != 2) {
    error = "the streams' JACK ports did not appear";
    return {};
  }
  for (int ch = 0; ch < 2; ++ch) {
    for (const auto& sys : (*pb)->ports("^system:capture_")) (void)(*pb)->disconnect(sys, ins[ch]);
    (void)(*pb)->connect(ext.portName(true, ch), ins[ch]);
    (void)(*pb)->connect(outs[ch], ext.portName(false, ch));
  }
  std::this_thread::sleep_for(1500ms);  // the bridge fills, the drift loop settles
  ext.arm();
  if (!waitUntil([&] { return ext.done(); }, std::chrono::milliseconds(60000 + chirps * 1000))) {
    error = "the recording did not finish";
    return {};
  }
  std::vector<double> delays_ms;
  const auto& rec = ext.recordedLeft();
  for (int k = 0; k < chirps; ++k) {
    const std::size_t from = static_cast<std::size_t>(k) * kPeriodFrames;
    const std::span<const float> window(rec.data() + from,
                                        std::min(rec.size() - from, kPeriodFrames + kMaxLagFrames));
    const audio::DelayEstimate d = audio::estimateDelay(chirp_l, window, kMaxLagFrames, kRate);
    if (d.found) delays_ms.push_back(1e3 * d.delay_frames / kRate);
  }
  return delays_ms;
}

// 0: local split passthrough (the reference), 1: opus, 2: l16 over the network.
void BM_AudioAddedLatency(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const double seconds = envValue("PERISCOPE_BENCH_AUDIO_S", 10);
  const int chirps = std::max(2, static_cast<int>(seconds * kRate / kPeriodFrames));
  for (auto _ : state) {
    testing::JackDummyServer server(64);
    if (!server.ready()) {
      state.SkipWithError("jackd -d dummy did not start");
      return;
    }
    std::string error;
    std::vector<double> local_ms, net_ms;
    {  // the local path on the same server, in the same run
      auto c = jackAudio("pbloc");
      c.mode = audio::StreamMode::kSplit;
      auto p = audio::openPassthrough(c);
      if (!p) {
        state.SkipWithError(p.error().message.c_str());
        return;
      }
      local_ms = measureChirps("pbloc", chirps, error);
    }
    if (which > 0 && error.empty()) {
      const std::string codec = which == 1 ? "opus" : "l16";
      const std::string client = "pbnet" + codec;
      auto clk = NodeClockServer::start("127.0.0.1", 0, "127.0.0.1");
      if (!clk) {
        state.SkipWithError(clk.error().message.c_str());
        return;
      }
      NetworkConfig nc;
      nc.audio_codec = *core::enumValue(kAudioCodecNames, codec);
      nc.audio_port = test::freeLoopbackPort(SOCK_DGRAM, true);
      nc.node_audio_port = test::freeLoopbackPort(SOCK_DGRAM, true);
      nc.clock_port = (*clk)->port();
      nc.audio_jitter_buffer_ms = envValue("PERISCOPE_BENCH_AUDIO_JITTER_BUFFER_MS", 10);
      const auto ac = jackAudio(client);
      auto src = NetworkAudioSource::open(nc, kRate);
      if (!src) {
        state.SkipWithError(src.error().message.c_str());
        return;
      }
      auto p = audio::openStreamPassthrough(ac, std::move(*src));
      if (!p) {
        state.SkipWithError(p.error().message.c_str());
        return;
      }
      auto node = MicrophoneStreamer::start(ac, nc);
      if (!node) {
        state.SkipWithError(node.error().message.c_str());
        return;
      }
      net_ms = measureChirps(client, chirps, error);
      const auto st = (*p)->status();
      state.counters["underruns"] = static_cast<double>(st.underrun_count);
      state.counters["bridge_target_ms"] = st.latency.bridge_target_ms;
      if (st.stream) state.counters["network_delay_ms"] = st.stream->network_delay_ms;
    }
    if (!error.empty()) {
      state.SkipWithError(error.c_str());
      return;
    }
    state.counters["chirps"] = chirps;
    state.counters["local_found"] = static_cast<double>(local_ms.size());
    state.counters["local_p50_ms"] = percentileOf(local_ms, 0.5);
    if (which > 0) {
      state.counters["network_found"] = static_cast<double>(net_ms.size());
      state.counters["network_p50_ms"] = percentileOf(net_ms, 0.5);
      state.counters["network_p95_ms"] = percentileOf(net_ms, 0.95);
      state.counters["added_p50_ms"] = percentileOf(net_ms, 0.5) - percentileOf(local_ms, 0.5);
    }
  }
  state.SetLabel(which == 0 ? "local split" : which == 1 ? "opus" : "l16");
}
BENCHMARK(BM_AudioAddedLatency)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace periscope::network
