// tests/test_network_srt.cpp — RTP over SRT (network.transport = "srt") on loopback: frames keep
// their capture times, 1 % loss is retransmitted away without a freeze, a wrong passphrase is
// refused with a clear error that never holds the passphrase, a vanished node shows as a
// stalled stream and its return restores the picture, strangers are refused, no port listens
// beyond the configured ones, and the passphrase appears in no log or config dump.
#include <arpa/inet.h>
#include <gst/gst.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "capture/frame_code.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/frame_mailbox.h"
#include "network/network_config.h"
#include "network/network_source.h"
#include "network/shared_clock.h"
#include "network/src/srt_transport.h"
#include "network/video_sender.h"
#include "network_test_support.h"
#include "support/udp_impairment_proxy.h"

namespace periscope::network {
namespace {

using namespace std::chrono_literals;

const std::string kPassphrase = "periscope-srt-test-7f3a9c";  // searched for in every output
const std::string kOtherPassphrase = "not-the-same-passphrase-1";

// The node (clock server + SRT listener) and the headset (SRT caller) on free loopback ports;
// with a proxy, the headset calls the proxy, which relays both ways to the node.
struct SrtLink {
  core::FrameMailbox mailbox;  // first: it outlives the source publishing into it
  NetworkConfig node_cfg;
  NetworkConfig head_cfg;
  std::unique_ptr<NodeClockServer> clock;
  std::unique_ptr<UdpImpairmentProxy> proxy;
  std::unique_ptr<NetworkSource> source;
  std::unique_ptr<VideoSender> sender;

  void open(const std::string& codec, const std::string& node_passphrase,
            const std::string& head_passphrase, bool with_proxy = false) {
    NetworkConfig c;
    c.transport = Transport::kSrt;
    c.video_codec = *core::enumValue(kVideoCodecNames, codec);
    c.video_port = 0;
    c.node_video_port = 0;
    c.srt_latency_ms = 200;
    c.h264_key_interval_frames = 600;
    auto clk = NodeClockServer::start("127.0.0.1", 0);
    ASSERT_TRUE(clk) << clk.error().message;
    clock = std::move(*clk);
    c.clock_port = clock->port();
    // Learn a free pair for the node, then let the headset call it (or the proxy in front).
    node_cfg = c;
    node_cfg.srt_passphrase = node_passphrase;
    node_cfg.video_port = 9;  // replaced once the headset's port is known
    auto s0 = VideoSender::open(node_cfg, 60);
    ASSERT_TRUE(s0) << s0.error().message;
    node_cfg.node_video_port = (*s0)->rtpPort();
    s0->reset();
    head_cfg = c;
    head_cfg.srt_passphrase = head_passphrase;
    head_cfg.node_video_port = node_cfg.node_video_port;
    if (with_proxy) {
      auto p = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", node_cfg.node_video_port);
      ASSERT_TRUE(p) << p.error().message;
      proxy = std::move(*p);
      head_cfg.node_video_port = proxy->listenPort();
      head_cfg.check_node_port = false;  // RTCP comes from the node's port, not the proxy's
      node_cfg.check_node_port = false;  // the caller is the proxy's own socket
    }
    auto src = NetworkSource::open(head_cfg, kWidth, kHeight, nullptr);
    ASSERT_TRUE(src) << src.error().message;
    source = std::move(*src);
    node_cfg.video_port = source->videoPort();
    openSender();
    source->start(mailbox);
  }
  void openSender() {
    auto s = VideoSender::open(node_cfg, 60);
    ASSERT_TRUE(s) << s.error().message;
    sender = std::move(*s);
  }
  ~SrtLink() {
    if (source) source->stop();
  }
};

TEST(NetworkSrt, FramesArriveWithTheirCaptureTime) {
  for (const std::string codec : {"jpeg", "h264"}) {
    SrtLink link;
    ASSERT_NO_FATAL_FAILURE(link.open(codec, kPassphrase, kPassphrase));
    Pump pump(*link.sender);
    core::StereoFrame frame;
    ASSERT_NE(nextFrame(link.mailbox, frame, 5s), 0) << codec << ": " << link.source->hudLine();
    int read_back = 0, mismatched = 0;
    for (int i = 0; i < 20; ++i) {
      ASSERT_NE(nextFrame(link.mailbox, frame, 2s), 0) << codec << ": " << link.source->hudLine();
      for (const auto& found : capture::findFrameCodes(capture::viewOf(frame))) {
        ++read_back;
        // The NTP-64 stamp rode inside SRT: the capture time is the frame code's, within the
        // shared clock's error on loopback.
        if (std::llabs(found.code.capture_ns - frame.capture_ns) > core::kNsPerMs) ++mismatched;
      }
    }
    EXPECT_GT(read_back, 10) << codec;
    EXPECT_EQ(mismatched, 0) << codec;
    EXPECT_EQ(link.source->stats().frames_without_time, 0u) << codec;
    EXPECT_NE(link.source->hudLine().find("over SRT"), std::string::npos);
  }
}

// Local UDP ports of this process's sockets (from /proc: inodes of our fds in /proc/net/udp).
std::set<int> ownUdpPorts() {
  std::set<std::string> inodes;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const auto target = std::filesystem::read_symlink(e.path(), ec).string();
    if (!ec && target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::set<int> ports;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      std::string sl, local, remote, st, queues, tr, retr, uid, timeout, inode;
      ss >> sl >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode;
      if (inodes.count(inode))
        ports.insert(std::stoi(local.substr(local.find(':') + 1), nullptr, 16));
    }
  }
  return ports;
}

TEST(NetworkSrt, NoPortBeyondTheConfiguredOnesAndStrangersAreRefused) {
  const std::set<int> before = ownUdpPorts();
  SrtLink link;
  ASSERT_NO_FATAL_FAILURE(link.open("jpeg", kPassphrase, kPassphrase));
  Pump pump(*link.sender);
  core::StereoFrame frame;
  ASSERT_NE(nextFrame(link.mailbox, frame, 5s), 0) << link.source->hudLine();
  std::set<int> added;
  for (int p : ownUdpPorts())
    if (!before.count(p)) added.insert(p);
  const int node = link.node_cfg.node_video_port, head = link.source->videoPort();
  const std::set<int> configured = {node, node + 1, head, head + 1, link.clock->port()};
  int unconfigured = 0;
  for (int p : added) unconfigured += configured.count(p) ? 0 : 1;
  // The only other socket is the clock follower's own (it sends requests, reads their replies).
  EXPECT_LE(unconfigured, 1) << "SRT opened a port beyond the configured ones";
  for (int p : {node, head}) EXPECT_TRUE(added.count(p)) << p << " is SRT's, bound as configured";

  // A stranger with the right passphrase but from another port: the node refuses it.
  NetworkConfig stranger = link.head_cfg;
  stranger.video_port = 0;
  stranger.clock_port = link.clock->port();
  auto other = NetworkSource::open(stranger, kWidth, kHeight, nullptr);
  ASSERT_TRUE(other) << other.error().message;
  core::FrameMailbox other_mailbox;
  (*other)->start(other_mailbox);
  EXPECT_TRUE(eventually([&] { return link.sender->stats().srt_callers_refused > 0; }, 5s));
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ((*other)->stats().frames_received, 0u);
  (*other)->stop();
  EXPECT_NE(nextFrame(link.mailbox, frame, 2s), 0) << "the headset's own stream goes on";
}

TEST(NetworkSrt, OnePercentLossIsRetransmittedWithoutAFreeze) {
  SrtLink link;
  ASSERT_NO_FATAL_FAILURE(link.open("h264", kPassphrase, kPassphrase, /*with_proxy=*/true));
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 10;
  imp.loss_percent = 1;
  link.proxy->setImpairment(imp);
  Pump pump(*link.sender);
  // A freeze bound generous for a loaded machine, still well under RTP's key frame freezes.
  expectStreamKeepsDelivering(link.mailbox, 4s, 500ms, 60, "h264 over SRT",
                              clockUncertainty(*link.source));
  const auto st = link.source->stats();
  std::printf(
      "headset: %llu frames received, %llu lost, %llu lost silently, %llu damaged dropped, "
      "%llu stalls, %llu key frame requests; node: %llu key frame requests; %s\n",
      static_cast<unsigned long long>(st.frames_received),
      static_cast<unsigned long long>(st.packets_lost),
      static_cast<unsigned long long>(st.packets_lost_silently),
      static_cast<unsigned long long>(st.frames_damaged_dropped),
      static_cast<unsigned long long>(st.stalls),
      static_cast<unsigned long long>(st.key_frame_requests),
      static_cast<unsigned long long>(link.sender->stats().key_frame_requests),
      link.source->hudLine().c_str());
  const auto c = link.proxy->counters();
  // The headset calls through the proxy, so the node's media are the proxy's replies: media
  // must have been lost, not only the headset's acknowledgements on their way to the node.
  std::printf("SRT through the proxy: %llu datagrams, %llu lost (%llu of them media)\n",
              static_cast<unsigned long long>(c.received), static_cast<unsigned long long>(c.lost),
              static_cast<unsigned long long>(c.replies_lost));
  EXPECT_GT(c.replies_lost, 0u) << "the proxy lost no media: the test proves nothing";
  // SRT resent what the proxy lost: RTP saw no gap, so no key frame was needed. Over RTP/UDP
  // the same impairment freezes h264 for 0.6-1.7 s (docs/network.md).
  EXPECT_LE(link.source->stats().packets_lost, 2u) << link.source->hudLine();
}

TEST(NetworkSrt, WrongPassphraseIsRefusedWithAClearErrorNamingNeitherPassphrase) {
  SrtLink link;
  ASSERT_NO_FATAL_FAILURE(link.open("jpeg", kPassphrase, kOtherPassphrase));
  Pump pump(*link.sender);
  ASSERT_TRUE(eventually(
      [&] { return link.source->status().reason.find("wrong passphrase") != std::string::npos; },
      8s))
      << link.source->status().reason;
  const auto st = link.source->status();
  EXPECT_EQ(st.state, core::SourceState::kNoSignal);
  EXPECT_NE(st.reason.find(kSrtPassphraseEnv), std::string::npos) << "names where it comes from";
  for (const std::string& secret : {kPassphrase, kOtherPassphrase}) {
    EXPECT_EQ(st.reason.find(secret), std::string::npos);
    EXPECT_EQ(link.source->hudLine().find(secret), std::string::npos);
  }
  EXPECT_EQ(link.source->stats().frames_received, 0u);
}

TEST(NetworkSrt, VanishedNodeStallsTheStreamAndItsReturnRestoresThePicture) {
  SrtLink link;
  ASSERT_NO_FATAL_FAILURE(link.open("h264", kPassphrase, kPassphrase));
  core::StereoFrame frame;
  {
    Pump pump(*link.sender);
    ASSERT_NE(nextFrame(link.mailbox, frame, 5s), 0) << link.source->hudLine();
  }
  link.sender.reset();  // the node vanishes: its SRT socket closes
  EXPECT_TRUE(
      eventually([&] { return link.source->status().state == core::SourceState::kNoSignal; }, 3s))
      << link.source->status().reason;
  EXPECT_NE(link.source->status().reason.find("stream stalled"), std::string::npos)
      << link.source->status().reason;
  while (link.mailbox.takeNewest(frame)) {
  }
  // The node comes back on the same port: SRT reconnects by itself.
  ASSERT_NO_FATAL_FAILURE(link.openSender());
  const core::TimestampNs back = core::Clock::nowNs();
  {
    Pump pump(*link.sender);
    const core::TimestampNs shown = nextFrame(link.mailbox, frame, 10s);
    ASSERT_NE(shown, 0) << "no picture after the node returned; " << link.source->hudLine() << "; "
                        << link.source->status().reason;
    EXPECT_GE(frame.capture_ns, back - 50 * core::kNsPerMs) << "a frame of the new node";
    EXPECT_TRUE(
        eventually([&] { return link.source->status().state == core::SourceState::kRunning; }, 2s));
  }

  // It vanishes again and comes back with another passphrase: refused, said so, and the
  // stream stays stalled (the display keeps the last frame) rather than showing anything.
  link.sender.reset();
  EXPECT_TRUE(
      eventually([&] { return link.source->status().state == core::SourceState::kNoSignal; }, 3s));
  while (link.mailbox.takeNewest(frame)) {
  }
  link.node_cfg.srt_passphrase = kOtherPassphrase;
  ASSERT_NO_FATAL_FAILURE(link.openSender());
  const auto frames_before = link.source->stats().frames_received;
  Pump pump(*link.sender);
  EXPECT_TRUE(eventually(
      [&] { return link.source->status().reason.find("wrong passphrase") != std::string::npos; },
      8s))
      << link.source->status().reason;
  const auto st = link.source->status();
  EXPECT_EQ(st.state, core::SourceState::kNoSignal);
  EXPECT_NE(st.reason.find("stream stalled"), std::string::npos) << st.reason;
  EXPECT_EQ(link.source->stats().frames_received, frames_before);
  EXPECT_FALSE(link.mailbox.takeNewest(frame)) << "nothing new was shown";
}

TEST(NetworkSrt, PassphraseIsRequiredAndCheckedWithoutBeingEchoed) {
  NetworkConfig c;
  c.transport = Transport::kSrt;
  c.video_port = 0;
  c.node_video_port = 0;
  ::unsetenv(kSrtPassphraseEnv);
  auto none = VideoSender::open(c, 60);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find(kSrtPassphraseEnv), std::string::npos);
  c.srt_passphrase = "short";
  auto shortp = NetworkSource::open(c, kWidth, kHeight, nullptr);
  ASSERT_FALSE(shortp);
  EXPECT_NE(shortp.error().message.find("10-79"), std::string::npos);
  EXPECT_EQ(shortp.error().message.find("short"), std::string::npos) << shortp.error().message;
  // The environment variable takes the config's place.
  ::setenv(kSrtPassphraseEnv, kPassphrase.c_str(), 1);
  auto from_env = detail::srtPassphrase(c);
  ::unsetenv(kSrtPassphraseEnv);
  ASSERT_TRUE(from_env);
  EXPECT_EQ(*from_env, kPassphrase);
}

TEST(NetworkSrt, PassphraseIsInNoConfigDumpAndNoGStreamerLog) {
  // The config: effective() (what `periscope config` prints and run folders keep) and the
  // example never hold it; a badly typed value is not echoed either.
  auto table =
      toml::parse("[network]\ntransport = \"srt\"\nsrt_passphrase = \"" + kPassphrase + "\"\n");
  core::ConfigBinder b(&table);
  NetworkConfig c;
  auto section = b.section("network", "network");
  bindNetworkConfig(section, c);
  ASSERT_TRUE(b.finish()) << b.finish().error().message;
  EXPECT_EQ(c.srt_passphrase, kPassphrase);
  std::ostringstream dump;
  dump << toml::toml_formatter(b.effective()) << b.exampleToml();
  EXPECT_EQ(dump.str().find(kPassphrase), std::string::npos) << dump.str();
  auto bad = toml::parse("[network]\nsrt_passphrase = [\"" + kPassphrase + "\"]\n");
  core::ConfigBinder bb(&bad);
  NetworkConfig cc;
  auto bad_section = bb.section("network", "network");
  bindNetworkConfig(bad_section, cc);
  ASSERT_FALSE(bb.finish());
  EXPECT_EQ(bb.finish().error().message.find(kPassphrase), std::string::npos);

  // GStreamer's own log at its most verbose for the SRT elements and pipeline parsing.
  static std::mutex log_mutex;
  static std::string log;
  gst_init(nullptr, nullptr);
  gst_debug_set_active(TRUE);
  gst_debug_remove_log_function(gst_debug_log_default);
  const auto sink = +[](GstDebugCategory*, GstDebugLevel, const gchar*, const gchar*, gint,
                        GObject*, GstDebugMessage* message, gpointer) {
    std::lock_guard lock(log_mutex);
    if (const gchar* text = gst_debug_message_get(message)) log += std::string(text) + "\n";
  };
  gst_debug_add_log_function(sink, nullptr, nullptr);
  gst_debug_set_threshold_from_string("srt*:9,GST_PIPELINE:9,default:9,GST_PROPERTIES:9", TRUE);
  {
    SrtLink link;
    ASSERT_NO_FATAL_FAILURE(link.open("jpeg", kPassphrase, kPassphrase));
    Pump pump(*link.sender);
    core::StereoFrame frame;
    EXPECT_NE(nextFrame(link.mailbox, frame, 5s), 0) << link.source->hudLine();
  }
  gst_debug_remove_log_function(sink);
  gst_debug_set_threshold_from_string("", TRUE);
  gst_debug_set_default_threshold(GST_LEVEL_NONE);
  std::lock_guard lock(log_mutex);
  EXPECT_GT(log.size(), 0u) << "GStreamer logged nothing: the check would prove nothing";
  EXPECT_EQ(log.find(kPassphrase), std::string::npos) << "the passphrase is in GStreamer's log";
}

}  // namespace
}  // namespace periscope::network
