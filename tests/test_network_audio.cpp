// tests/test_network_audio.cpp — the robot node's microphone to the headset's ears over loopback,
// on a private JACK dummy server: a signal played into the node's input comes out of the
// headset's output with its frequency intact and a measured delay, through loss, jitter,
// reordering and an outage, and nothing from a stranger is played.
#include <arpa/inet.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <thread>

#include "audio/delay_estimate.h"
#include "audio/jack_patch.h"
#include "audio/passthrough.h"
#include "audio/supervisor.h"
#include "core/clock.h"
#include "jack_test_server.h"
#include "loopback_ports.h"
#include "network/microphone_streamer.h"
#include "network/network_audio_source.h"
#include "network/shared_clock.h"
#include "support/udp_impairment_proxy.h"
#include "test_support.h"

namespace periscope::network {
namespace {

using namespace std::chrono_literals;
constexpr double kRate = 48000.0;

// The signal the node's "microphone" hears: the delay-estimate chirp, a pause, then a sine.
struct Signal {
  std::vector<float> left, right;
  std::size_t sine_start = 0;
  double sine_hz = 997.0;
};

Signal chirpThenSine(double sine_s) {
  audio::TestSignalSettings ts;
  ts.amplitude = 0.3;
  Signal s;
  s.left = audio::testSignal(ts, 0);
  s.right = audio::testSignal(ts, 1);
  s.left.resize(s.left.size() + 4800, 0.0f);  // 100 ms pause
  s.right.resize(s.left.size(), 0.0f);
  s.sine_start = s.left.size();
  const auto n = static_cast<std::size_t>(sine_s * kRate);
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = static_cast<float>(
        0.3 * std::sin(2 * std::numbers::pi * s.sine_hz * static_cast<double>(i) / kRate));
    s.left.push_back(v);
    s.right.push_back(v);
  }
  return s;
}

// Frequency from the median interval between positive-going zero crossings (interpolated)
// over [from, to) of `x`: an underrun's dropout spoils a few intervals, not the estimate. 0 if
// fewer than 10 crossings.
double zeroCrossingHz(const std::vector<float>& x, std::size_t from, std::size_t to) {
  std::vector<double> periods;
  double previous = -1;
  for (std::size_t i = std::max<std::size_t>(from, 1); i < std::min(to, x.size()); ++i) {
    if (x[i - 1] < 0 && x[i] >= 0 &&
        x[i] - x[i - 1] > 0.02) {  // a steep crossing: the sine, not noise
      const double t = static_cast<double>(i - 1) + x[i - 1] / (x[i - 1] - x[i]);
      if (previous >= 0) periods.push_back(t - previous);
      previous = t;
    }
  }
  if (periods.size() < 10) return 0.0;
  std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
  return kRate / periods[periods.size() / 2];
}

double rms(const std::vector<float>& x, std::size_t from, std::size_t to) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = from; i < std::min(to, x.size()); ++i, ++n) sum += double(x[i]) * x[i];
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

audio::AudioConfig jackAudio(const std::string& client) {
  audio::AudioConfig c;
  c.host_api = audio::HostApi::kJack;
  c.jack_client_name = client;
  c.highpass_enabled = false;  // the signal comes back as it went in
  return c;
}

// The node (clock server + microphone streamer) and the headset (network audio source inside
// a stream passthrough) in one process on one JACK server, on free loopback ports; `proxy`
// puts an impairment proxy on the RTP path.
struct AudioLink {
  testing::JackDummyServer server{64};
  std::unique_ptr<NodeClockServer> clock;
  std::unique_ptr<MicrophoneStreamer> node;
  std::unique_ptr<audio::Passthrough> headset;
  std::unique_ptr<UdpImpairmentProxy> proxy;
  NetworkConfig head_cfg;
  int head_port = 0;  // the headset's bound RTP audio port

  void open(const std::string& codec, bool with_proxy, const std::string& client) {
    ASSERT_TRUE(server.ready()) << server.error();
    auto clk = NodeClockServer::start("127.0.0.1", 0);
    ASSERT_TRUE(clk) << clk.error().message;
    clock = std::move(*clk);
    NetworkConfig c;
    c.audio_codec = *core::enumValue(kAudioCodecNames, codec);
    c.audio_port = 0;
    c.node_audio_port = 0;
    c.clock_port = clock->port();
    c.audio_jitter_buffer_ms = with_proxy ? 40 : 10;
    const audio::AudioConfig ac = jackAudio(client);
    // The headset must know the node's port before it filters: find a free pair for the node.
    c.node_audio_port = test::freeLoopbackPort(SOCK_DGRAM, true);
    ASSERT_GT(c.node_audio_port, 0);
    head_cfg = c;
    head_cfg.check_node_port = !with_proxy;  // a relay sends from its own port
    auto src = NetworkAudioSource::open(head_cfg, kRate);
    ASSERT_TRUE(src) << src.error().message;
    head_port = (*src)->audioPort();
    auto p = audio::openStreamPassthrough(ac, std::move(*src));
    ASSERT_TRUE(p) << p.error().message;
    headset = std::move(*p);
    NetworkConfig node_cfg = c;
    node_cfg.audio_port = head_port;
    if (with_proxy) {
      auto px = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", head_port);
      ASSERT_TRUE(px) << px.error().message;
      proxy = std::move(*px);
      node_cfg.audio_port = proxy->listenPort();  // RTCP still goes to head_port + 1
    }
    auto n = MicrophoneStreamer::start(ac, node_cfg);
    ASSERT_TRUE(n) << n.error().message;
    node = std::move(*n);
  }
};

// Wires `ext` into the node's input (PortAudio's ports in `node_client`) and the headset's
// output (in `head_client`; the same client when both run in this process).
void patch(const std::string& node_client, const std::string& head_client,
           testing::JackSignalClient& ext) {
  auto pb = audio::JackPatchbay::open(head_client + "_patch");
  ASSERT_TRUE(pb) << pb.error().message;
  std::vector<std::string> ins, outs;
  for (int i = 0; i < 1000 && (ins.size() < 2 || outs.size() < 2); ++i) {
    ins = (*pb)->ports("^" + node_client + "[^:]*:in_");
    outs = (*pb)->ports("^" + head_client + "[^:]*:out_");
    std::this_thread::sleep_for(20ms);  // the node opens its microphone on its own thread
  }
  ASSERT_EQ(ins.size(), 2u);
  ASSERT_EQ(outs.size(), 2u);
  for (int ch = 0; ch < 2; ++ch) {
    for (const auto& sys : (*pb)->ports("^system:capture_")) (void)(*pb)->disconnect(sys, ins[ch]);
    ASSERT_TRUE((*pb)->connect(ext.portName(true, ch), ins[ch]));
    ASSERT_TRUE((*pb)->connect(outs[ch], ext.portName(false, ch)));
  }
}

bool waitFor(const std::function<bool()>& ok, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (ok()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return ok();
}

core::StreamInputState streamState(const audio::Passthrough& p) {
  const auto st = p.status();
  return st.stream ? st.stream->state : core::StreamInputState::kWaiting;
}

void expectToneArrives(const std::string& codec, const std::string& client) {
  AudioLink link;
  ASSERT_NO_FATAL_FAILURE(link.open(codec, false, client));
  const Signal sig = chirpThenSine(1.0);
  const std::size_t max_lag = 9600;  // 200 ms
  testing::JackSignalClient ext("ext_" + client, sig.left, sig.right, sig.left.size() + max_lag);
  ASSERT_TRUE(ext.ok());
  ASSERT_NO_FATAL_FAILURE(patch(client, client, ext));
  // Silence streams first: the bridge fills and the drift loop starts before the signal.
  ASSERT_TRUE(
      waitFor([&] { return streamState(*link.headset) == core::StreamInputState::kPlaying; }, 10s))
      << "no audio arrived from the node";
  std::this_thread::sleep_for(500ms);
  ext.arm();
  ASSERT_TRUE(waitFor([&] { return ext.done(); }, 30s));
  const auto chirp = audio::testSignal(audio::TestSignalSettings{48000.0, 0.25, 0.3}, 0);
  const audio::DelayEstimate d = audio::estimateDelay(chirp, ext.recordedLeft(), max_lag, kRate);
  ASSERT_TRUE(d.found) << codec << ": the chirp did not come back (peak " << d.peak << ")";
  const auto from = sig.sine_start + static_cast<std::size_t>(d.delay_frames) + 2400;
  const auto to = from + 36000;  // 0.75 s of the sine
  const double hz_l = zeroCrossingHz(ext.recordedLeft(), from, to);
  const double hz_r = zeroCrossingHz(ext.recordedRight(), from, to);
  // The bridge corrects by at most 0.2 % (audio/portaudio/pa_stream_passthrough.cpp).
  EXPECT_NEAR(hz_l, sig.sine_hz, sig.sine_hz * 0.003) << codec;
  EXPECT_NEAR(hz_r, sig.sine_hz, sig.sine_hz * 0.003) << codec;
  EXPECT_NEAR(rms(ext.recordedLeft(), from, to), 0.3 / std::sqrt(2.0), 0.05) << codec;
  const auto st = link.headset->status();
  ASSERT_TRUE(st.stream);
  std::printf(
      "%s: microphone -> ears %.2f ms (%.1f frames, peak %.2f); bridge target %.2f ms; network "
      "delay %.2f ms; %llu underruns, %llu lost\n",
      codec.c_str(), 1e3 * d.delay_frames / kRate, d.delay_frames, d.peak,
      st.latency.bridge_target_ms, st.stream->network_delay_ms,
      static_cast<unsigned long long>(st.underrun_count),
      static_cast<unsigned long long>(st.stream->packets_lost));
  EXPECT_LT(d.delay_frames, 0.2 * kRate);  // generous: the figure is in bench_network
  EXPECT_GE(st.stream->network_delay_ms, 0.0) << "capture times did not come through";
  EXPECT_LT(st.stream->network_delay_ms, 200.0);
  EXPECT_EQ(st.stream->foreign_dropped, 0u);
}

TEST(NetworkAudio, OpusToneArrivesWithItsFrequencyAndAMeasuredDelay) {
  expectToneArrives("opus", "psnaopus");
}

TEST(NetworkAudio, L16ToneArrivesWithItsFrequencyAndAMeasuredDelay) {
  expectToneArrives("l16", "psnal16");
}

// Loss, jitter, reordering and duplicates, then a dead link: the stream goes "stalled" (silence,
// the output keeps calling back), then plays the tone again once the link returns.
void expectImpairmentAndOutageSurvive(const std::string& codec, const std::string& client) {
  AudioLink link;
  ASSERT_NO_FATAL_FAILURE(link.open(codec, true, client));
  Impairment imp;
  imp.loss_percent = 2;
  imp.delay_ms = 20;
  imp.jitter_ms = 5;
  imp.reorder_percent = 2;
  imp.duplicate_percent = 2;
  link.proxy->setImpairment(imp);
  const Signal sig = chirpThenSine(5.0);
  const std::size_t total = sig.left.size() + 9600;
  testing::JackSignalClient ext("ext_" + client, sig.left, sig.right, total);
  ASSERT_TRUE(ext.ok());
  ASSERT_NO_FATAL_FAILURE(patch(client, client, ext));
  ASSERT_TRUE(
      waitFor([&] { return streamState(*link.headset) == core::StreamInputState::kPlaying; }, 10s));
  ext.arm();
  // The chirp and a second of sine through the impairment, by the signal's own clock.
  ASSERT_TRUE(waitFor(
      [&] { return ext.played() >= sig.sine_start + static_cast<std::size_t>(kRate); }, 20s))
      << "the signal client played " << ext.played() << " frames";
  link.proxy->setOutage(true);
  EXPECT_TRUE(
      waitFor([&] { return streamState(*link.headset) == core::StreamInputState::kStalled; }, 3s))
      << "a dead link did not stall the stream";
  const std::uint64_t callbacks = link.headset->status().callback_count;
  std::this_thread::sleep_for(700ms);
  EXPECT_GT(link.headset->status().callback_count, callbacks) << "the output stopped";
  EXPECT_TRUE(link.headset->active());
  link.proxy->setOutage(false);
  const auto back = std::chrono::steady_clock::now();
  EXPECT_TRUE(
      waitFor([&] { return streamState(*link.headset) == core::StreamInputState::kPlaying; }, 2s))
      << "the stream did not resume";
  const auto resumed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - back).count();
  ASSERT_TRUE(waitFor([&] { return ext.done(); }, 30s));
  // The last second of the sine, long after the link returned: the tone is back, in tune.
  const std::size_t to = sig.left.size();
  const std::size_t from = to - 48000;
  const double hz = zeroCrossingHz(ext.recordedLeft(), from, to);
  const auto st = link.headset->status();
  ASSERT_TRUE(st.stream);
  std::printf(
      "%s impaired: resumed %.0f ms after the link returned; %llu lost, %llu concealed frames, "
      "%llu late frames dropped, %llu stalls, %llu underruns; tone %.2f Hz, rms %.3f\n",
      codec.c_str(), resumed_ms, static_cast<unsigned long long>(st.stream->packets_lost),
      static_cast<unsigned long long>(st.stream->concealed_frames),
      static_cast<unsigned long long>(st.stream->late_dropped_frames),
      static_cast<unsigned long long>(st.stream->stalls),
      static_cast<unsigned long long>(st.underrun_count), hz, rms(ext.recordedLeft(), from, to));
  EXPECT_NEAR(hz, sig.sine_hz, sig.sine_hz * 0.01) << codec;
  EXPECT_GT(rms(ext.recordedLeft(), from, to), 0.05) << codec;  // the tone is 0.21; silence 0
  EXPECT_GE(st.stream->stalls, 1u);
  EXPECT_GT(st.stream->packets_lost, 0u) << "the proxy's loss was not seen";
  EXPECT_GT(st.underrun_count, 0u) << "the outage should show as underruns";
  EXPECT_TRUE(link.headset->active());
}

TEST(NetworkAudio, OpusSurvivesLossJitterReorderingAndAnOutage) {
  expectImpairmentAndOutageSurvive("opus", "psnaimpo");
}

TEST(NetworkAudio, L16SurvivesLossJitterReorderingAndAnOutage) {
  expectImpairmentAndOutageSurvive("l16", "psnaimpl");
}

// A stranger on the node's address but not its port sends loud L16 RTP to the headset's audio
// port: every datagram is dropped and counted, and the headset plays only the node's stream
// (silence: nothing is connected to the node's input).
TEST(NetworkAudio, MediaFromAStrangerIsDroppedAndCounted) {
  AudioLink link;
  ASSERT_NO_FATAL_FAILURE(link.open("l16", false, "psnaforeign"));
  ASSERT_TRUE(
      waitFor([&] { return streamState(*link.headset) == core::StreamInputState::kPlaying; }, 10s));
  const int stranger = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(stranger, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(static_cast<std::uint16_t>(link.head_port));
  constexpr int kPackets = 150;
  constexpr std::size_t kFrames = 480;  // 10 ms at 48 kHz
  float loudest_db = -120;
  for (int n = 0; n < kPackets; ++n) {
    std::vector<std::uint8_t> pkt(12 + kFrames * 4);
    pkt[0] = 0x80;
    pkt[1] = 96;
    pkt[2] = static_cast<std::uint8_t>(n >> 8);
    pkt[3] = static_cast<std::uint8_t>(n);
    const std::uint32_t ts = static_cast<std::uint32_t>(n * kFrames);
    for (int b = 0; b < 4; ++b) pkt[4 + b] = static_cast<std::uint8_t>(ts >> (24 - 8 * b));
    pkt[8] = 0x12;                                   // SSRC
    for (std::size_t i = 0; i < kFrames * 2; ++i) {  // full-scale square wave, 16-bit BE
      const std::int16_t v = (i / 2) % 48 < 24 ? 30000 : -30000;
      pkt[12 + 2 * i] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) >> 8);
      pkt[13 + 2 * i] = static_cast<std::uint8_t>(v & 0xff);
    }
    ASSERT_EQ(
        sendto(stranger, pkt.data(), pkt.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
        static_cast<ssize_t>(pkt.size()));
    std::this_thread::sleep_for(10ms);
    loudest_db = std::max(loudest_db, link.headset->status().meters.peak_left_db);
  }
  close(stranger);
  waitFor(
      [&] {
        const auto now = link.headset->status();
        return now.stream && now.stream->foreign_dropped >= static_cast<std::uint64_t>(kPackets);
      },
      20s);
  const auto st = link.headset->status();
  ASSERT_TRUE(st.stream);
  EXPECT_GE(st.stream->foreign_dropped, static_cast<std::uint64_t>(kPackets));
  EXPECT_LT(loudest_db, -60.0f) << "the stranger's square wave reached the ears";
  EXPECT_EQ(st.stream->state, core::StreamInputState::kPlaying);
}

// `periscope robot-node` itself, in a child process with its synthetic camera: the tone played
// into its microphone (JACK) comes out of this process's headset passthrough, in tune.
TEST(NetworkAudio, ToneThroughTheRobotNodeCommandArrives) {
  testing::JackDummyServer server{64};  // the child finds it through JACK_DEFAULT_SERVER
  ASSERT_TRUE(server.ready()) << server.error();
  NetworkConfig c;
  c.audio_codec = AudioCodec::kOpus;
  test::LoopbackPortSet ports;  // nine ports, none the same as or next to another
  c.clock_port = ports.take(SOCK_DGRAM);
  c.node_audio_port = ports.take(SOCK_DGRAM, true);
  c.audio_port = ports.take(SOCK_DGRAM, true);
  const int video_port = ports.take(SOCK_DGRAM, true);
  const int node_video_port = ports.take(SOCK_DGRAM, true);
  ASSERT_TRUE(c.clock_port && c.node_audio_port && c.audio_port && video_port && node_video_port);
  ports.release();
  auto src = NetworkAudioSource::open(c, kRate);
  ASSERT_TRUE(src) << src.error().message;
  auto head = audio::openStreamPassthrough(jackAudio("psheadcli"), std::move(*src));
  ASSERT_TRUE(head) << head.error().message;
  const std::string args = fmt::format(
      "--set audio.host_api=jack --set audio.jack_client_name=psnodecli --set "
      "network.audio_port={} "
      "--set network.node_audio_port={} --set network.clock_port={} --set network.video_port={} "
      "--set network.node_video_port={} --set camera.width_px=640 --set camera.height_px=240 --set "
      "camera.fps_hz=15 "
      "robot-node --camera synthetic --codec jpeg --audio-codec opus --seconds 120",
      c.audio_port, c.node_audio_port, c.clock_port, video_port, node_video_port);
  // The node runs until the tone is through and is then stopped (--seconds only caps a stuck
  // run): a fixed run length cut the sine short on a busy machine.
  test::BackgroundCommand node(test::periscopeCommand(args));
  const Signal sig = chirpThenSine(1.0);
  testing::JackSignalClient ext("ext_cli", sig.left, sig.right, sig.left.size() + 9600);
  ASSERT_TRUE(ext.ok());
  EXPECT_NO_FATAL_FAILURE(patch("psnodecli", "psheadcli", ext));
  EXPECT_TRUE(waitFor([&] { return streamState(**head) == core::StreamInputState::kPlaying; }, 20s))
      << "no audio from robot-node";
  ext.arm();
  EXPECT_TRUE(waitFor([&] { return ext.done(); }, 30s));
  node.stop();
  const test::CliRun node_run = node.wait();
  EXPECT_EQ(node_run.exit_code, 0) << node_run.out;
  EXPECT_NE(node_run.out.find("robot-node: audio opus"), std::string::npos) << node_run.out;
  const auto chirp = audio::testSignal(audio::TestSignalSettings{48000.0, 0.25, 0.3}, 0);
  const audio::DelayEstimate d = audio::estimateDelay(chirp, ext.recordedLeft(), 9600, kRate);
  ASSERT_TRUE(d.found) << "the chirp did not come back (peak " << d.peak << ")";
  const auto from = sig.sine_start + static_cast<std::size_t>(d.delay_frames) + 2400;
  EXPECT_NEAR(zeroCrossingHz(ext.recordedLeft(), from, from + 36000), sig.sine_hz,
              sig.sine_hz * 0.003);
  std::printf("robot-node: microphone -> ears %.2f ms\n", 1e3 * d.delay_frames / kRate);
}

// The headset's supervisor takes its input from the network: audio.csv's stream columns and the
// state are reported, and a node that never appears is "waiting", not an error.
TEST(NetworkAudio, SupervisorReportsTheStreamState) {
  testing::JackDummyServer server{64};
  ASSERT_TRUE(server.ready()) << server.error();
  NetworkConfig c;
  c.audio_codec = AudioCodec::kOpus;
  c.audio_port = 0;
  c.node_audio_port = 0;
  c.clock_port = 0;
  auto clk = NodeClockServer::start("127.0.0.1", 0);
  ASSERT_TRUE(clk) << clk.error().message;
  c.clock_port = (*clk)->port();
  audio::AudioConfig ac = jackAudio("psnasup");
  ac.input = audio::AudioInput::kNetwork;
  ac.status_period_ms = 50;
  audio::AudioSupervisor sup(
      ac,
      [c]() -> core::Result<std::unique_ptr<core::StreamInput>> {
        auto s = NetworkAudioSource::open(c, 48000);
        if (!s) return s.error();
        return std::unique_ptr<core::StreamInput>(std::move(*s));
      },
      nullptr);
  ASSERT_TRUE(waitFor([&] { return sup.state().running; }, 10s)) << sup.state().last_error;
  const auto st = sup.state();
  ASSERT_TRUE(st.status && st.status->stream);
  EXPECT_EQ(st.status->stream->state, core::StreamInputState::kWaiting);
  EXPECT_NE(st.status->latency.summary.find("network input"), std::string::npos);
}

}  // namespace
}  // namespace periscope::network
