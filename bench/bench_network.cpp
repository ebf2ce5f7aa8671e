// bench/bench_network.cpp — remote operation on loopback (docs/network.md): the latency the
// network path adds over the local camera path per codec (1280x480 at 60 fps, side by side in
// one run), the longest display freeze through 30 ms delay / 10 ms jitter / 1 % loss, and the
// shared clock's offset error against the true zero offset (both ends read one CLOCK_MONOTONIC).
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <gst/gst.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <thread>
#include <vector>

#include "capture/frame_code.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "loopback_ports.h"
#include "network/network_source.h"
#include "network/shared_clock.h"
#include "support/udp_impairment_proxy.h"
#include "network/video_sender.h"

namespace periscope::network {
namespace {

const char* const kCodecs[] = {"raw", "jpeg", "h264"};

// Each freeze over 150 ms goes to GStreamer's debug log (category bench-freeze, level INFO) with
// what the counters did during it, so GST_DEBUG=bench-freeze:4,rtpjitterbuffer:5,... puts it
// next to the jitter buffer's and the RTX elements' own lines, on the same clock.
GstDebugCategory* freezeCategory() {
  static GstDebugCategory* cat = [] {
    GstDebugCategory* c = nullptr;
    GST_DEBUG_CATEGORY_INIT(c, "bench-freeze", 0, "bench_network freezes over 150 ms");
    return c;
  }();
  return cat;
}
constexpr int kWanMtuBytes = 1400;  // the impaired (WAN) runs' packet size

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

double envSeconds(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

// PERISCOPE_BENCH_TRANSPORT = srt: RTP over SRT (latency PERISCOPE_BENCH_SRT_LATENCY_MS, 120).
bool benchOverSrt() {
  const char* v = std::getenv("PERISCOPE_BENCH_TRANSPORT");
  return v && std::string(v) == "srt";
}

// Node and headset on loopback; with `imp`, an impairment proxy on the RTP path (over SRT: on
// the SRT connection, both ways, the headset calling the proxy).
struct Loopback {
  core::FrameMailbox mailbox;  // first: it must outlive the source publishing into it
  std::unique_ptr<NodeClockServer> clock;
  std::unique_ptr<NetworkSource> source;
  std::unique_ptr<VideoSender> sender;
  std::unique_ptr<UdpImpairmentProxy> proxy;
  std::unique_ptr<UdpImpairmentProxy> rtcp_proxy;  // over SRT: the headset's RTCP to the node

  std::string open(const std::string& codec, int w, int h, double jitter_ms,
                   const Impairment* imp) {
    auto clk = NodeClockServer::start("127.0.0.1", 0);
    if (!clk) return clk.error().message;
    clock = std::move(*clk);
    NetworkConfig c;
    c.video_codec = *core::enumValue(kVideoCodecNames, codec);
    c.video_port = test::freeLoopbackPort(SOCK_DGRAM, true);
    c.node_video_port = test::freeLoopbackPort(SOCK_DGRAM, true);
    c.clock_port = clock->port();
    c.jitter_buffer_ms = jitter_ms;
    c.check_node_port = imp == nullptr;  // a relay sends from its own port
    // Packet size: the latency runs take the default, auto (loopback's path: 64 kB datagrams,
    // so few per raw frame); the impaired runs model a WAN and keep 1400-byte packets, as one
    // lost 64 kB datagram through a lossy link is another experiment. 0 = auto.
    c.mtu_bytes = static_cast<int>(
        envSeconds("PERISCOPE_BENCH_MTU_BYTES", imp ? kWanMtuBytes : NetworkConfig{}.mtu_bytes));
    c.fec_percent = static_cast<int>(envSeconds("PERISCOPE_BENCH_FEC_PERCENT", c.fec_percent));
    c.retransmission = envSeconds("PERISCOPE_BENCH_RETRANSMISSION", c.retransmission ? 1 : 0) != 0;
    c.rtx_history_ms =
        static_cast<int>(envSeconds("PERISCOPE_BENCH_RTX_HISTORY_MS", c.rtx_history_ms));
    c.rtx_wait_ms = static_cast<int>(envSeconds("PERISCOPE_BENCH_RTX_WAIT_MS", c.rtx_wait_ms));
    if (const char* r = std::getenv("PERISCOPE_BENCH_H264_RECOVERY")) {
      auto recovery = core::enumValue(kH264RecoveryNames, r);
      if (!recovery) return std::string("PERISCOPE_BENCH_H264_RECOVERY: ") + r + "?";
      c.h264_recovery = *recovery;
      c.h264_encoder = H264Encoder::kX264;
    }
    c.h264_key_interval_frames = static_cast<int>(
        envSeconds("PERISCOPE_BENCH_H264_KEY_INTERVAL_FRAMES", c.h264_key_interval_frames));
    if (benchOverSrt()) {
      c.transport = Transport::kSrt;
      c.srt_passphrase = "bench-network-srt-passphrase";
      c.srt_latency_ms = static_cast<int>(envSeconds("PERISCOPE_BENCH_SRT_LATENCY_MS", 120));
    }
    NetworkConfig head = c;
    if (imp && benchOverSrt()) {
      // The headset calls the proxy, which relays both ways; a second proxy on the next port
      // carries the headset's RTCP (key frame requests) to the node, impaired the same.
      const int port = test::freeLoopbackPort(SOCK_DGRAM, true);
      auto p =
          UdpImpairmentProxy::start("127.0.0.1", port, "127.0.0.1", c.node_video_port, *imp, 11);
      if (!p) return p.error().message;
      proxy = std::move(*p);
      auto r = UdpImpairmentProxy::start("127.0.0.1", port + 1, "127.0.0.1", c.node_video_port + 1,
                                         *imp, 12);
      if (!r) return r.error().message;
      rtcp_proxy = std::move(*r);
      head.node_video_port = port;
    }
    auto src = NetworkSource::open(head, w, h, nullptr);
    if (!src) return src.error().message;
    source = std::move(*src);
    NetworkConfig n = c;
    if (imp && !benchOverSrt()) {
      auto p = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", c.video_port, *imp, 11);
      if (!p) return p.error().message;
      proxy = std::move(*p);
      n.video_port = proxy->listenPort();  // RTCP still goes to the headset's own next port
    }
    auto s = VideoSender::open(n, 60);
    if (!s) return s.error().message;
    sender = std::move(*s);
    source->start(mailbox);
    return {};
  }
};

// A paced 1280x480 60 fps synthetic camera: every frame goes into `local` (the local camera
// path) and to the network sender, stamped with the same capture time.
struct Camera {
  std::atomic<bool> stop{false};
  std::thread thread;
  Camera(core::FrameMailbox& local, VideoSender& sender) {
    thread = std::thread([this, &local, &sender] {
      capture::SyntheticOptions o;
      core::StereoFrame frame;
      const core::TimestampNs start = core::Clock::nowNs();
      const core::DurationNs period = core::sToNs(1.0 / o.fps_hz);
      for (std::uint32_t n = 0; !stop.load(); ++n) {
        core::Clock::sleepUntilNs(start + static_cast<core::DurationNs>(n) * period);
        capture::drawSyntheticFrame(frame, o, n, core::Clock::nowNs());
        (void)sender.send(frame);
        local.publish(frame);
      }
    });
  }
  ~Camera() {
    stop.store(true);
    thread.join();
  }
};

// Capture -> mailbox take, local and networked, in one run; `added_p50_ms` is the difference.
void BM_AddedLatencyOverLocal(benchmark::State& state) {
  const std::string codec = kCodecs[state.range(0)];
  const double seconds = envSeconds("PERISCOPE_BENCH_NETWORK_S", 10);
  const double jitter_buffer_ms =
      envSeconds("PERISCOPE_BENCH_JITTER_BUFFER_MS", NetworkConfig{}.jitter_buffer_ms);
  std::vector<double> local_ms, net_ms;
  std::uint64_t lost = 0;
  int mtu_bytes = 0;
  for (auto _ : state) {
    Loopback link;
    if (auto e = link.open(codec, 1280, 480, jitter_buffer_ms, nullptr); !e.empty()) {
      state.SkipWithError(e.c_str());
      return;
    }
    core::FrameMailbox local;
    {
      Camera camera(local, *link.sender);
      core::StereoFrame a, b;
      const core::TimestampNs end = core::Clock::nowNs() + core::sToNs(seconds);
      const core::TimestampNs warm = core::Clock::nowNs() + core::kNsPerS;
      while (core::Clock::nowNs() < end) {
        const core::TimestampNs now = core::Clock::nowNs();
        if (local.takeNewest(a) && now > warm) local_ms.push_back(core::nsToMs(now - a.capture_ns));
        if (link.mailbox.takeNewest(b) && now > warm)
          net_ms.push_back(core::nsToMs(now - b.capture_ns));
        core::Clock::sleepUntilNs(now + 200 * core::kNsPerUs);
      }
    }
    lost = link.source->stats().packets_lost;
    mtu_bytes = link.sender->mtuBytes();
  }
  state.counters["local_p50_ms"] = percentile(local_ms, 0.5);
  state.counters["network_p50_ms"] = percentile(net_ms, 0.5);
  state.counters["network_p95_ms"] = percentile(net_ms, 0.95);
  state.counters["added_p50_ms"] = percentile(net_ms, 0.5) - percentile(local_ms, 0.5);
  state.counters["network_frames"] = static_cast<double>(net_ms.size());
  state.counters["local_frames"] = static_cast<double>(local_ms.size());
  state.counters["packets_lost"] = static_cast<double>(lost);
  state.counters["mtu_bytes"] = mtu_bytes;  // the largest RTP packet the node chose
  state.SetLabel(benchOverSrt() ? codec + " over SRT" : codec);
}
BENCHMARK(BM_AddedLatencyOverLocal)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

// The counters a freeze is read from, taken at each delivered frame.
struct Snapshot {
  NetworkSourceStats source;
  VideoSenderStats sender;
  ProxyCounters proxy;
  static Snapshot of(const Loopback& link) {
    return {link.source->stats(), link.sender->stats(), link.proxy->counters()};
  }
};

void traceFreeze(double gap_ms, const Snapshot& a, const Snapshot& b) {
  const auto d = [](std::uint64_t x, std::uint64_t y) { return static_cast<long long>(y - x); };
  GST_CAT_INFO(freezeCategory(),
               "freeze %.1f ms: proxy got %lld sent %lld dropped %lld; headset lost %lld silent "
               "%lld rebuilt %lld resent %lld; node resend requests %lld resent %lld key frame "
               "requests %lld",
               gap_ms, d(a.proxy.received, b.proxy.received),
               d(a.proxy.forwarded, b.proxy.forwarded), d(a.proxy.lost, b.proxy.lost),
               d(a.source.packets_lost, b.source.packets_lost),
               d(a.source.packets_lost_silently, b.source.packets_lost_silently),
               d(a.source.packets_recovered, b.source.packets_recovered),
               d(a.source.packets_resent, b.source.packets_resent),
               d(a.sender.resend_requests, b.sender.resend_requests),
               d(a.sender.packets_resent, b.sender.packets_resent),
               d(a.sender.key_frame_requests, b.sender.key_frame_requests));
}

// 30 ms delay, 10 ms jitter, 1 % loss: the longest gap between delivered frames (what the
// display would freeze for) over PERISCOPE_BENCH_FREEZE_S seconds (60 by default), and every
// 10th delivered frame's code checked against the capture time it arrived with.
void BM_FreezeUnderImpairment(benchmark::State& state) {
  const std::string codec = kCodecs[state.range(0)];
  const double seconds = envSeconds("PERISCOPE_BENCH_FREEZE_S", 60);
  const double jitter_buffer_ms = envSeconds("PERISCOPE_BENCH_JITTER_BUFFER_MS", 30);
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 10;
  imp.loss_percent = 1;
  double longest_ms = 0;
  int freezes_over_200 = 0, checked = 0, mismatched = 0, frames = 0;
  double packets_lost = 0, key_frame_requests = 0, recovered = 0, damaged_dropped = 0;
  int mtu_bytes = 0;
  double resent = 0, resend_requests = 0, resent_by_node = 0, silent = 0;
  for (auto _ : state) {
    Loopback link;
    if (auto e = link.open(codec, 1280, 480, jitter_buffer_ms, &imp); !e.empty()) {
      state.SkipWithError(e.c_str());
      return;
    }
    core::FrameMailbox local;
    Camera camera(local, *link.sender);
    core::StereoFrame f;
    const core::TimestampNs end = core::Clock::nowNs() + core::sToNs(seconds);
    core::TimestampNs last = 0;
    // The counters are read per frame only while the trace is on: each read takes the FEC
    // lock the streaming thread's gap path takes too, and the measured run should not pay it.
    const bool tracing = gst_debug_category_get_threshold(freezeCategory()) >= GST_LEVEL_INFO;
    Snapshot before = tracing ? Snapshot::of(link) : Snapshot{};
    while (core::Clock::nowNs() < end) {
      const core::TimestampNs now = core::Clock::nowNs();
      if (link.mailbox.takeNewest(f)) {
        const Snapshot after = tracing ? Snapshot::of(link) : Snapshot{};
        if (last != 0) {
          const double gap = core::nsToMs(now - last);
          longest_ms = std::max(longest_ms, gap);
          if (gap > 200) ++freezes_over_200;
          if (tracing && gap > 150) traceFreeze(gap, before, after);
        }
        before = after;
        last = now;
        if (++frames % 10 == 0) {
          auto codes = capture::findFrameCodes(capture::viewOf(f));
          if (!codes.empty()) {
            ++checked;
            if (std::llabs(codes[0].code.capture_ns - f.capture_ns) > core::kNsPerMs) ++mismatched;
          }
        }
      }
      core::Clock::sleepUntilNs(now + 500 * core::kNsPerUs);
    }
    packets_lost = static_cast<double>(link.source->stats().packets_lost);
    recovered = static_cast<double>(link.source->stats().packets_recovered);
    damaged_dropped = static_cast<double>(link.source->stats().frames_damaged_dropped);
    key_frame_requests = static_cast<double>(link.sender->stats().key_frame_requests);
    mtu_bytes = link.sender->mtuBytes();
    resent = static_cast<double>(link.source->stats().packets_resent);
    silent = static_cast<double>(link.source->stats().packets_lost_silently);
    resend_requests = static_cast<double>(link.sender->stats().resend_requests);
    resent_by_node = static_cast<double>(link.sender->stats().packets_resent);
  }
  state.counters["packets_lost"] = packets_lost;               // RTP packets the headset never got
  state.counters["key_frame_requests"] = key_frame_requests;   // as the node saw them
  state.counters["packets_recovered"] = recovered;             // rebuilt from FEC parity
  state.counters["frames_damaged_dropped"] = damaged_dropped;  // intra refresh: not shown
  state.counters["packets_resent"] = resent;                   // RTX: resends put in place
  state.counters["packets_lost_silently"] = silent;     // missing, neither announced nor rebuilt
  state.counters["resend_requests"] = resend_requests;  // RTX: as the node saw them
  state.counters["resent_by_node"] = resent_by_node;    // RTX: of those, in its history
  state.counters["longest_freeze_ms"] = longest_ms;
  state.counters["freezes_over_200ms"] = freezes_over_200;
  state.counters["frames"] = frames;
  state.counters["codes_checked"] = checked;
  state.counters["codes_mismatched"] = mismatched;
  state.counters["mtu_bytes"] = mtu_bytes;  // 1400 unless PERISCOPE_BENCH_MTU_BYTES says
  state.SetLabel(benchOverSrt() ? codec + " over SRT" : codec);
}
BENCHMARK(BM_FreezeUnderImpairment)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

// The follower's offset against the true zero, sampled every 50 ms for 5 s after locking.
void BM_ClockOffsetError(benchmark::State& state) {
  std::vector<double> err_ms, unc_ms;
  for (auto _ : state) {
    auto server = NodeClockServer::start("127.0.0.1", 0);
    auto follower = NodeClockFollower::start("127.0.0.1", (*server)->port());
    if (!server || !follower) {
      state.SkipWithError("clock did not start");
      return;
    }
    const core::TimestampNs end = core::Clock::nowNs() + 5 * core::kNsPerS;
    while (core::Clock::nowNs() < end) {
      const ClockEstimate e = (*follower)->estimate();
      if (e.synchronised) {
        err_ms.push_back(std::abs(core::nsToMs(e.offset_ns)));
        unc_ms.push_back(core::nsToMs(e.uncertainty_ns));
      }
      core::Clock::sleepUntilNs(core::Clock::nowNs() + 50 * core::kNsPerMs);
    }
  }
  state.counters["offset_error_p50_ms"] = percentile(err_ms, 0.5);
  state.counters["offset_error_max_ms"] = percentile(err_ms, 1.0);
  state.counters["uncertainty_p50_ms"] = percentile(unc_ms, 0.5);
  state.counters["samples"] = static_cast<double>(err_ms.size());
}
BENCHMARK(BM_ClockOffsetError)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace periscope::network
