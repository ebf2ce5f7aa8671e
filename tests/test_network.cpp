// tests/test_network.cpp — robot node to headset over loopback: every codec delivers frames
// with capture times in the headset's clock, the shared clock agrees with the true (zero)
// offset, strangers are dropped, and the display side survives loss, jitter and outages.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <thread>

#include "capture/frame_code.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "network/network_config.h"
#include "network/network_source.h"
#include "network/shared_clock.h"
#include "network/src/clock_estimate.h"
#include "network/src/rtcp_pacing.h"
#include "network/video_sender.h"
#include "network_test_support.h"
#include "support/udp_impairment_proxy.h"

namespace periscope::network {
namespace {

using namespace std::chrono_literals;

// One node (clock server + video sender) and one headset (network source) on loopback, all on
// free ports; frames are drawn and sent by the test itself at `fps_hz`.
struct Link {
  core::FrameMailbox mailbox;  // first: it outlives the source publishing into it
  NetworkConfig node_cfg;
  NetworkConfig head_cfg;
  std::unique_ptr<NodeClockServer> clock;
  std::unique_ptr<NetworkSource> source;
  std::unique_ptr<VideoSender> sender;
  std::unique_ptr<UdpImpairmentProxy> proxy;

  // proxy: put an impairment proxy between the node's RTP and the headset. `tweak` changes the
  // configuration both sides start from.
  void open(const std::string& codec, bool with_proxy = false,
            int fec_percent = NetworkConfig{}.fec_percent,
            const std::function<void(NetworkConfig&)>& tweak = {}) {
    NetworkConfig c;
    c.fec_percent = fec_percent;
    // Through the proxy the link is a WAN's: 1400-byte packets, as on one, not loopback's 64 kB
    // (one lost datagram would cost a whole raw frame's worth of others).
    if (with_proxy) c.mtu_bytes = 1400;
    if (tweak) tweak(c);
    c.video_codec = *core::enumValue(kVideoCodecNames, codec);
    c.video_port = 0;
    c.node_video_port = 0;
    c.clock_port = 0;
    c.h264_key_interval_frames = 600;  // recovery must come from the key frame request
    auto clk = NodeClockServer::start("127.0.0.1", 0);
    ASSERT_TRUE(clk) << clk.error().message;
    clock = std::move(*clk);
    c.clock_port = clock->port();
    // The headset must know the node's ports before it filters: open the sender's sockets first.
    NetworkConfig sender_cfg = c;
    sender_cfg.video_port = 9;  // replaced below once the headset's port is known
    head_cfg = c;
    head_cfg.check_node_port = !with_proxy;  // a relay sends from its own port
    auto s0 = VideoSender::open(sender_cfg, 60);
    ASSERT_TRUE(s0) << s0.error().message;
    head_cfg.node_video_port = (*s0)->rtpPort();
    auto src = NetworkSource::open(head_cfg, kWidth, kHeight, nullptr);
    ASSERT_TRUE(src) << src.error().message;
    source = std::move(*src);
    const int head_port = source->videoPort();
    node_cfg = head_cfg;
    node_cfg.node_video_port = (*s0)->rtpPort();
    s0->reset();  // free the node's ports, reopen them sending to the headset (or the proxy)
    node_cfg.video_port = head_port;
    if (with_proxy) {
      auto p = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", head_port);
      ASSERT_TRUE(p) << p.error().message;
      proxy = std::move(*p);
      // The proxy carries RTP only; RTCP goes straight to the headset's next port.
      node_cfg.video_port = proxy->listenPort();
    }
    auto s = VideoSender::open(node_cfg, 60);
    ASSERT_TRUE(s) << s.error().message;
    sender = std::move(*s);
    source->start(mailbox);
  }

  ~Link() {
    if (source) source->stop();
  }
};

void expectFramesDecodeWithTheirCaptureTime(const std::string& codec) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open(codec));
  std::thread pump([&] { sendFrames(*link.sender, 2500ms); });
  core::StereoFrame got;
  int checked = 0;
  const auto deadline = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < deadline && checked < 10) {
    if (!link.mailbox.takeNewest(got)) {
      std::this_thread::sleep_for(5ms);
      continue;
    }
    const core::TimestampNs arrived = core::Clock::nowNs();
    auto codes = capture::findFrameCodes(capture::viewOf(got));
    if (codes.empty()) continue;  // a jpeg/h264 frame may blur the small code; count the rest
    // The frame code holds the node's capture time; the frame carries it, through the shared
    // clock, in this process's clock. On loopback both are the same clock (true offset 0).
    EXPECT_NEAR(static_cast<double>(got.capture_ns), static_cast<double>(codes[0].code.capture_ns),
                1e6)
        << codec;
    EXPECT_LE(got.capture_ns, arrived);
    EXPECT_GT(got.capture_ns, arrived - 2 * core::kNsPerS);
    ++checked;
  }
  EXPECT_EQ(link.source->status().state, core::SourceState::kRunning);
  pump.join();
  const auto st = link.source->stats();
  EXPECT_GE(checked, 10) << codec << ": frames whose code was read back; " << link.source->hudLine()
                         << " before clock " << st.frames_before_clock << " state "
                         << link.source->status().reason << "; sender key frame requests "
                         << link.sender->stats().key_frame_requests << ", ours "
                         << st.key_frame_requests;
  EXPECT_EQ(st.foreign_dropped, 0u);
  EXPECT_EQ(st.frames_without_time, 0u) << "every frame carries its NTP-64 capture time";
}

TEST(NetworkVideo, TheSmallTestPatternDecodesLocally) {
  core::StereoFrame frame;
  capture::drawSyntheticFrame(frame, smallPattern(), 7, 123456789);
  auto codes = capture::findFrameCodes(capture::viewOf(frame));
  ASSERT_EQ(codes.size(), 2u);
  EXPECT_EQ(codes[0].code.capture_ns, 123456789);
}

TEST(NetworkVideo, RawFramesArriveWithTheirCaptureTime) {
  expectFramesDecodeWithTheirCaptureTime("raw");
}
TEST(NetworkVideo, JpegFramesArriveWithTheirCaptureTime) {
  expectFramesDecodeWithTheirCaptureTime("jpeg");
}
TEST(NetworkVideo, H264FramesArriveWithTheirCaptureTime) {
  expectFramesDecodeWithTheirCaptureTime("h264");
}

TEST(NetworkFaults, H264PictureReturnsWithinOneSecondAfterAnOutage) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open("h264", /*with_proxy=*/true));
  Pump pump(*link.sender);
  core::StereoFrame frame;
  ASSERT_NE(nextFrame(link.mailbox, frame, 3s), 0) << link.source->hudLine();
  link.proxy->setOutage(true);
  // The dead link shows as a stalled stream, not an end or a failure.
  EXPECT_TRUE(
      eventually([&] { return link.source->status().state != core::SourceState::kRunning; }, 20s));
  const auto during = link.source->status();
  EXPECT_EQ(during.state, core::SourceState::kNoSignal);
  EXPECT_NE(during.reason.find("stream stalled"), std::string::npos) << during.reason;
  while (link.mailbox.takeNewest(frame)) {
  }
  const core::TimestampNs back = core::Clock::nowNs();
  link.proxy->setOutage(false);
  const core::TimestampNs shown = nextFrame(link.mailbox, frame, 3s);
  ASSERT_NE(shown, 0) << "no picture after the link returned; " << link.source->hudLine();
  // Goal: picture within 1 s of the link returning (the key frame request does it; the
  // periodic key frame is 600 frames away in this test).
  EXPECT_LT(shown - back, core::kNsPerS) << core::nsToMs(shown - back) << " ms";
  // Not one from long before the outage ended: the node resends (RTX) only what it still keeps
  // (rtx_history_ms) of what it sent into the dead link, so the first frame back may be one of
  // those, under its own capture time.
  EXPECT_GE(frame.capture_ns, back - core::msToNs(link.node_cfg.rtx_history_ms + 100.0))
      << "a frame captured at the end of the outage";
  EXPECT_GT(link.proxy->counters().outage_dropped, 0u);
  EXPECT_TRUE(
      eventually([&] { return link.source->status().state == core::SourceState::kRunning; }, 20s))
      << link.source->status().reason;
}

// The goals' link: 30 ms one way, +-10 ms of jitter, 1 % loss.
Impairment goalImpairment() {
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 10;
  imp.loss_percent = 1;
  return imp;
}

// Delay, jitter, loss, reordering and duplication together: frames keep coming, each with its
// own capture time (read back from the picture), in order.
void expectFramesSurviveImpairment(const std::string& codec) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open(codec, /*with_proxy=*/true));
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 3;
  imp.loss_percent = 1;
  imp.reorder_percent = 2;
  imp.duplicate_percent = 2;
  link.proxy->setImpairment(imp);
  Pump pump(*link.sender);
  // The freeze goal (200 ms) is measured in bench_network; here only a generous bound. h264's is
  // wider: a lost packet costs a key-frame request and a large key frame, which may itself lose
  // a packet (0.6-1.7 s freezes measured, docs/network.md); the stream must still not stop.
  const auto bound = codec == "h264" ? 1500ms : 1000ms;
  expectStreamKeepsDelivering(link.mailbox, 3s, bound, 30, codec + " " + link.source->hudLine(),
                              clockUncertainty(*link.source));
  const auto c = link.proxy->counters();
  EXPECT_GT(c.lost + c.duplicated + c.reordered, 0u);
}

TEST(NetworkFaults, JpegSurvivesLossJitterReorderingAndDuplicates) {
  expectFramesSurviveImpairment("jpeg");
}
TEST(NetworkFaults, H264SurvivesLossJitterReorderingAndDuplicates) {
  expectFramesSurviveImpairment("h264");
}

// The freeze goal's link (30 ms delay, +-10 ms jitter, 1 % loss) on the camera's full frames:
// h264 over plain RTP keeps delivering, every frame under its own capture time, because the
// node's parity packets (fec_percent, on by default) rebuild most lost packets on the headset
// without a round trip; only the few it cannot rebuild cost a key frame. Without parity every
// loss costs one (the old behaviour: most of the proxy's losses unrebuilt, 0.7-1.2 s freezes).
void expectH264KeepsDeliveringAtOnePercentLoss(int fec_percent) {
  Link link;
  // Parity alone: with retransmission most losses would be resent before parity is needed.
  ASSERT_NO_FATAL_FAILURE(link.open("h264", /*with_proxy=*/true, fec_percent,
                                    [](NetworkConfig& c) { c.retransmission = false; }));
  link.proxy->setImpairment(goalImpairment());
  Pump pump(*link.sender, 60, capture::SyntheticOptions{});  // 1280x480, the camera's size
  // The gap bound only says the stream never stalls (on this loaded machine a loss FEC could
  // not rebuild still costs a key frame: 0.3-0.7 s measured); what parity changes is how many
  // losses cost one.
  // 60 frames in 10 s, not 600: with two busy loops beside it this 2-core machine encodes and
  // decodes 1280x480 h264 at 12-19 fps, and the test is about loss, not speed.
  const auto w = expectStreamKeepsDelivering(link.mailbox, 10s, 2000ms, 60, "h264 over RTP",
                                             clockUncertainty(*link.source));
  const auto st = link.source->stats();
  const auto c = link.proxy->counters();
  EXPECT_GT(c.lost, 20u) << "the proxy lost too little: the test proves nothing";
  EXPECT_GT(st.packets_recovered, 0u) << link.source->hudLine();
  // The proxy's losses include parity packets, which need no rebuilding; a third is generous.
  EXPECT_LE(st.packets_lost * 3, c.lost)
      << st.packets_lost << " of " << c.lost << " lost packets not rebuilt; "
      << st.packets_recovered << " rebuilt";
  EXPECT_EQ(st.frames_without_time, 0u);
  std::printf("h264 over RTP: %llu lost not rebuilt, %llu rebuilt, longest gap %.0f ms\n",
              static_cast<unsigned long long>(st.packets_lost),
              static_cast<unsigned long long>(st.packets_recovered),
              core::nsToMs(w.longest_gap_ns));
}

TEST(NetworkFaults, H264OverRtpRebuildsLossWithFecAndKeepsDelivering) {
  expectH264KeepsDeliveringAtOnePercentLoss(NetworkConfig{}.fec_percent);
}

// The same link without parity, run by hand to see the test above fail the old way.
TEST(NetworkFaults, DISABLED_H264OverRtpWithoutFec) {
  expectH264KeepsDeliveringAtOnePercentLoss(0);
}

// The same link with parity and retransmission (the defaults): what parity cannot rebuild the
// headset asks for (RTCP NACK) and the node resends (RTX), so hardly any loss is left to cost a
// key frame. With parity alone 12-24 % of the missing packets stayed unrebuilt (docs/network.md);
// here at most a tenth may. `retransmission` false (the DISABLED_ twin) shows it failing.
void expectH264ResendsWhatParityCannotRebuild(bool retransmission) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open("h264", /*with_proxy=*/true, NetworkConfig{}.fec_percent,
                                    [&](NetworkConfig& c) { c.retransmission = retransmission; }));
  link.proxy->setImpairment(goalImpairment());
  Pump pump(*link.sender, 60, capture::SyntheticOptions{});
  const auto w = expectStreamKeepsDelivering(link.mailbox, 10s, 1500ms, 60, "h264 with RTX",
                                             clockUncertainty(*link.source));
  const auto st = link.source->stats();
  const auto sent = link.sender->stats();
  const auto c = link.proxy->counters();
  EXPECT_GT(c.lost, 20u) << "the proxy lost too little: the test proves nothing";
  EXPECT_GT(st.packets_resent, 0u) << link.source->hudLine();
  EXPECT_GT(sent.packets_resent, 0u) << sent.resend_requests << " requests";
  // Left for the key frame: announced lost (neither rebuilt nor resent) or dropped silently.
  const std::uint64_t left = st.packets_lost + st.packets_lost_silently;
  EXPECT_LE(left * 10, c.lost) << left << " of " << c.lost << " lost packets neither rebuilt nor "
                               << "resent; " << st.packets_recovered << " rebuilt, "
                               << st.packets_resent << " resent";
  EXPECT_EQ(st.frames_without_time, 0u);
  std::printf(
      "h264 with RTX: %llu resent, %llu rebuilt, %llu left of %llu lost, %llu key frame "
      "requests, longest gap %.0f ms\n",
      static_cast<unsigned long long>(st.packets_resent),
      static_cast<unsigned long long>(st.packets_recovered), static_cast<unsigned long long>(left),
      static_cast<unsigned long long>(c.lost),
      static_cast<unsigned long long>(sent.key_frame_requests), core::nsToMs(w.longest_gap_ns));
}

TEST(NetworkFaults, H264OverRtpResendsWhatParityCannotRebuild) {
  expectH264ResendsWhatParityCannotRebuild(true);
}

TEST(NetworkFaults, DISABLED_H264OverRtpResendsWhatParityCannotRebuildWithoutRtx) {
  expectH264ResendsWhatParityCannotRebuild(false);
}

// rtpsession's rtcp-fraction is bits per second. The headset's RTCP must not be held back by
// its bandwidth share: RFC 3550's spacing for the session's three members (node media and RTX
// SSRCs, the headset) and a 100-byte report with a NACK in it stays under the minimum
// interval, so the minimum (15 ms) paces the NACKs and key frame requests. At 20000 bit/s this
// was 160 ms, and the requests after a first one in an interval waited for its end.
TEST(NetworkRtcp, ResendRequestsArePacedByTheMinimumIntervalNotTheBandwidth) {
  const detail::RtcpPacing rtx = detail::headsetRtcpPacing();
  const double receivers_bits_per_s = 0.75 * rtx.bandwidth_bits_per_s;
  const double spacing_ms = 8.0 * 100 * 3 / receivers_bits_per_s * 1000;
  EXPECT_LE(spacing_ms, rtx.min_interval_ms) << rtx.bandwidth_bits_per_s << " bit/s";
  EXPECT_LE(rtx.min_interval_ms, 20.0);
}

// A node that forgets its packets before the headset's request can reach it (a 10 ms history
// against a 30 ms one-way delay): requests find nothing to resend, so every loss parity cannot
// rebuild falls back to a key frame, and no frame with a hole is shown under its capture time.
// (validate() refuses a history shorter than rtx_wait_ms; the parts here are opened directly.)
TEST(NetworkFaults, H264WithTooShortAnRtxHistoryFallsBackToKeyFrames) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open("h264", /*with_proxy=*/true, NetworkConfig{}.fec_percent,
                                    [](NetworkConfig& c) { c.rtx_history_ms = 10; }));
  link.proxy->setImpairment(goalImpairment());
  Pump pump(*link.sender, 60, capture::SyntheticOptions{});
  // The key frame path: 0.3-0.9 s gaps on this machine; the stream must not stop.
  expectStreamKeepsDelivering(link.mailbox, 8s, 2500ms, 40, "h264, short RTX history",
                              clockUncertainty(*link.source));
  const auto st = link.source->stats();
  const auto sent = link.sender->stats();
  EXPECT_GT(link.proxy->counters().lost, 10u) << "the proxy lost too little";
  EXPECT_GT(sent.resend_requests, 0u) << "the headset asked for nothing";
  EXPECT_LE(sent.packets_resent * 4, sent.resend_requests)
      << sent.packets_resent << " of " << sent.resend_requests << " requests resent";
  EXPECT_GT(st.packets_lost + st.packets_lost_silently, 0u) << link.source->hudLine();
  EXPECT_GT(sent.key_frame_requests, 0u) << "the losses were not recovered with key frames";
  EXPECT_EQ(st.frames_without_time, 0u);
}

TEST(ImpairmentProxy, ForwardsDropsAndDuplicatesAsConfigured) {
  // A plain receiver socket behind the proxy.
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  socklen_t len = sizeof(a);
  ::getsockname(rx, reinterpret_cast<sockaddr*>(&a), &len);
  Impairment imp;
  imp.loss_percent = 50;
  imp.duplicate_percent = 100;
  auto proxy = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", ntohs(a.sin_port), imp, 7);
  ASSERT_TRUE(proxy) << proxy.error().message;
  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to = a;
  to.sin_port = htons(static_cast<std::uint16_t>((*proxy)->listenPort()));
  // 200 one-byte datagrams from `fd` to `dest`.
  const auto send200 = [](int fd, const sockaddr_in& dest) {
    for (int i = 0; i < 200; ++i) {
      const auto b = static_cast<std::uint8_t>(i);
      ::sendto(fd, &b, 1, 0, reinterpret_cast<const sockaddr*>(&dest), sizeof(dest));
      std::this_thread::sleep_for(200us);
    }
  };
  // What reaches `fd` so far, added to `count`; `from` gets the last sender's address.
  const auto drain = [](int fd, int& count, sockaddr_in* from) {
    std::uint8_t b;
    socklen_t from_len = sizeof(sockaddr_in);
    while (::recvfrom(fd, &b, 1, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(from),
                      from ? &from_len : nullptr) == 1)
      ++count;
  };
  // Waits for the proxy to have passed on all it will (not a fixed time: its thread may be
  // descheduled on a loaded machine); it counts a datagram before it sends it, so the wait is
  // for what arrived, too.
  send200(tx, to);
  int got = 0;
  sockaddr_in relay{};  // the proxy's forwarding socket: replies to it go back to tx
  eventually(
      [&] {
        drain(rx, got, &relay);
        const auto now = (*proxy)->counters();
        return now.received == 200u && now.forwarded == 2 * (200u - now.lost) &&
               static_cast<std::uint64_t>(got) == now.forwarded;
      },
      20s);
  const auto c = (*proxy)->counters();
  EXPECT_EQ(c.received, 200u);
  EXPECT_GT(c.lost, 60u);
  EXPECT_LT(c.lost, 140u);
  EXPECT_EQ(c.duplicated, 200u - c.lost);
  EXPECT_EQ(c.forwarded, 2 * (200u - c.lost));
  EXPECT_EQ(c.replies_lost, 0u);
  EXPECT_EQ(static_cast<std::uint64_t>(got), c.forwarded);
  // Replies are impaired too, and their losses are told apart from the forward ones.
  send200(rx, relay);
  int replies = 0;
  eventually(
      [&] {
        drain(tx, replies, nullptr);
        const auto now = (*proxy)->counters();
        return now.received == 400u &&
               static_cast<std::uint64_t>(replies) == 2 * (200u - now.replies_lost);
      },
      20s);
  const auto r = (*proxy)->counters();
  EXPECT_EQ(r.received, 400u);
  EXPECT_GT(r.replies_lost, 60u);
  EXPECT_LT(r.replies_lost, 140u);
  EXPECT_EQ(r.lost - r.replies_lost, c.lost) << "forward losses unchanged by the replies";
  EXPECT_EQ(static_cast<std::uint64_t>(replies), 2 * (200u - r.replies_lost));
  (*proxy)->setOutage(true);
  const std::uint8_t b = 0;
  ::sendto(tx, &b, 1, 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
  eventually([&] { return (*proxy)->counters().outage_dropped >= 1u; }, 20s);
  EXPECT_EQ((*proxy)->counters().outage_dropped, 1u);
  ::close(tx);
  ::close(rx);
}

TEST(SharedClock, FollowerAgreesWithTheTrueZeroOffsetOnLoopback) {
  auto server = NodeClockServer::start("127.0.0.1", 0);
  ASSERT_TRUE(server) << server.error().message;
  ASSERT_GT((*server)->port(), 0);
  auto follower = NodeClockFollower::start("127.0.0.1", (*server)->port());
  ASSERT_TRUE(follower) << follower.error().message;
  // Waits for an estimate that claims 1 ms (a round trip under 2 ms), not for a fixed time: on
  // a loaded machine every reply of the first burst can be slow (one failed at load 9 after a
  // fixed 500 ms), and the follower keeps asking once a second until one is fast.
  ClockEstimate e;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    e = (*follower)->estimate();
    if (e.synchronised && e.rtt_ns > 0 && e.uncertainty_ns <= core::kNsPerMs) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(e.synchronised);
  ASSERT_LE(e.uncertainty_ns, core::kNsPerMs) << "no round trip under 2 ms in 30 s";
  EXPECT_GT(e.uncertainty_ns, 0);
  // Both ends read CLOCK_MONOTONIC: the true offset is 0, so it lies within the stated
  // uncertainty and the goal (error <= 1 ms) holds.
  EXPECT_LE(std::abs(e.offset_ns), e.uncertainty_ns) << "offset " << e.offset_ns << " ns";
  EXPECT_LE(std::abs(e.offset_ns), core::kNsPerMs) << "offset " << e.offset_ns << " ns";
}

// A loaded machine's first reply: a 282 ms round trip, good only to +-141 ms. Frames stamped
// with it were 141 ms off; the estimate waits for the burst and takes its best observation.
TEST(SharedClock, ASlowFirstObservationDoesNotLockTheOffset) {
  using namespace periscope::network::detail;
  constexpr core::DurationNs kMs = core::kNsPerMs;
  ClockObservations obs;
  obs.add({1000 * kMs, 1000 * kMs + 141 * kMs, 282 * kMs});
  EXPECT_FALSE(estimateFrom(obs, 0).synchronised);
  obs.add({1020 * kMs, 1020 * kMs + 30 * kMs, 60 * kMs});
  obs.add({1040 * kMs, 1040 * kMs + 2 * kMs, 4 * kMs});
  EXPECT_FALSE(estimateFrom(obs, 0).synchronised) << "three slow replies are not yet the burst";
  obs.add({1060 * kMs, 1060 * kMs + 10 * kMs, 20 * kMs});
  const ClockEstimate e = estimateFrom(obs, 5 * kMs);
  ASSERT_TRUE(e.synchronised);
  EXPECT_EQ(e.offset_ns, 2 * kMs) << "the shortest round trip's offset";
  EXPECT_EQ(e.uncertainty_ns, 2 * kMs);
  EXPECT_EQ(e.rtt_ns, 5 * kMs);
}

TEST(SharedClock, OneGoodObservationLocksAtOnceAndOnlyTheNewestCount) {
  using namespace periscope::network::detail;
  ClockObservations obs;
  obs.add({5'000'000, 5'030'000, 60'000});  // a LAN's 60 us round trip
  ClockEstimate e = estimateFrom(obs, 0);
  ASSERT_TRUE(e.synchronised);
  EXPECT_EQ(e.offset_ns, 30'000);
  // Eight newer, slower observations push it out of the ring: the estimate follows them.
  for (int i = 1; i <= static_cast<int>(kClockObservations); ++i)
    obs.add(
        {5'000'000 + i * 1'000'000'000LL, 5'000'000 + i * 1'000'000'000LL + 700'000, 1'400'000});
  e = estimateFrom(obs, 0);
  EXPECT_TRUE(e.synchronised);
  EXPECT_EQ(e.offset_ns, 700'000);
  EXPECT_EQ(e.uncertainty_ns, 700'000);
}

TEST(SharedClock, FollowerOfNoServerStaysUnsynchronised) {
  // A free port nobody serves: the follower must say so, not invent an offset.
  auto server = NodeClockServer::start("127.0.0.1", 0);
  ASSERT_TRUE(server);
  const int port = (*server)->port();
  server->reset();
  auto follower = NodeClockFollower::start("127.0.0.1", port);
  ASSERT_TRUE(follower);
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE((*follower)->estimate().synchronised);
}

TEST(NetworkSecurity, PacketsFromAnotherSenderAreDroppedAndCounted) {
  Link link;
  ASSERT_NO_FATAL_FAILURE(link.open("jpeg"));
  // A stranger on the same host but another port sends junk RTP to the headset's port.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(link.source->videoPort()));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  std::uint8_t junk[200] = {0x80, 26};
  for (int i = 0; i < 50; ++i)
    ::sendto(fd, junk, sizeof(junk), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  ::close(fd);
  sendFrames(*link.sender, 1000ms);
  eventually([&] { return link.source->stats().foreign_dropped >= 50u; }, 20s);
  const auto st = link.source->stats();
  EXPECT_GE(st.foreign_dropped, 50u);
  EXPECT_GT(st.frames_received, 5u) << "the node's own frames still arrive";
}

TEST(NetworkSecurity, BadAddressesAreRefusedNamingTheKey) {
  NetworkConfig c;
  c.node_address = "robot.local";
  auto src = NetworkSource::open(c, kWidth, kHeight, nullptr);
  ASSERT_FALSE(src);
  EXPECT_NE(src.error().message.find("network.node_address"), std::string::npos);
  NetworkConfig d;
  d.headset_address = "not-an-ip";
  d.node_video_port = 0;
  auto snd = VideoSender::open(d, 60);
  ASSERT_FALSE(snd);
  EXPECT_NE(snd.error().message.find("network.headset_address"), std::string::npos);
}

}  // namespace
}  // namespace periscope::network
