// tests/test_network_mtu.cpp — the node's packet size: the path MTU asked of the kernel (loopback
// carries 64 kB datagrams, a query that cannot be answered falls back to 1400 with a warning),
// network.mtu_bytes refused out of range naming the key, raw camera frames arriving whole in
// 64 kB datagrams, and the impairment proxy relaying such datagrams whole.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "capture/frame_code.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/config.h"
#include "core/frame_mailbox.h"
#include "network/network_config.h"
#include "network/network_source.h"
#include "network/shared_clock.h"
#include "network/src/packet_size.h"
#include "network/src/raw_frame_guard.h"
#include "network/video_sender.h"
#include "network_test_support.h"
#include "support/udp_impairment_proxy.h"

namespace periscope::network {
namespace {

using namespace std::chrono_literals;

TEST(PacketSize, LoopbackCarriesDatagramsFarLargerThanJumboFrames) {
  auto bytes = detail::pathUdpPayloadBytes("127.0.0.1");
  ASSERT_TRUE(bytes) << bytes.error().message;
  EXPECT_GT(*bytes, 9000);
  EXPECT_LE(*bytes, detail::kMaxUdpPayloadBytes);
  NetworkConfig c;  // auto is the default
  ASSERT_EQ(c.mtu_bytes, 0);
  const auto size = detail::choosePacketSize(c);
  EXPECT_FALSE(size.fell_back) << size.source;
  EXPECT_EQ(size.mtu_bytes, *bytes);
  EXPECT_NE(size.source.find("path MTU towards 127.0.0.1"), std::string::npos) << size.source;
}

TEST(PacketSize, IPv6LoopbackIsAskedWithItsOwnHeaders) {
  auto bytes = detail::pathUdpPayloadBytes("::1");
  if (!bytes) GTEST_SKIP() << "no IPv6 loopback here: " << bytes.error().message;
  EXPECT_GT(*bytes, 9000);
  EXPECT_LE(*bytes, detail::kMaxUdpPayloadBytes);
}

// Neither query sends anything: the broadcast address is refused by connect() itself (no
// SO_BROADCAST), and a name is not an address at all.
TEST(PacketSize, AQueryTheKernelCannotAnswerFallsBackTo1400SayingWhy) {
  for (const char* address : {"255.255.255.255", "headset.local"}) {
    auto bytes = detail::pathUdpPayloadBytes(address);
    ASSERT_FALSE(bytes) << address;
    EXPECT_NE(bytes.error().message.find(address), std::string::npos) << bytes.error().message;
    NetworkConfig c;
    c.headset_address = address;
    const auto size = detail::choosePacketSize(c);
    EXPECT_TRUE(size.fell_back) << address;
    EXPECT_EQ(size.mtu_bytes, detail::kFallbackMtuBytes);
    EXPECT_NE(size.source.find("falling back to 1400"), std::string::npos) << size.source;
    EXPECT_NE(size.source.find(address), std::string::npos) << size.source;
    EXPECT_EQ(detail::resolveMtuBytes(c, "video"), detail::kFallbackMtuBytes);
  }
}

TEST(PacketSize, AnExplicitSizeWinsOverThePath) {
  NetworkConfig c;
  c.mtu_bytes = 9000;
  const auto size = detail::choosePacketSize(c);
  EXPECT_EQ(size.mtu_bytes, 9000);
  EXPECT_FALSE(size.fell_back);
  EXPECT_EQ(size.source, "network.mtu_bytes");
  c.headset_address = "255.255.255.255";  // never asked
  EXPECT_EQ(detail::choosePacketSize(c).mtu_bytes, 9000);
}

// [network] mtu_bytes from a file: the binder's range and validate()'s hole below 400.
std::vector<std::string> mtuProblems(const std::string& toml_text) {
  auto table = toml::parse(toml_text);
  core::ConfigBinder root(&table);
  NetworkConfig c;
  auto section = root.section("network", "");
  bindNetworkConfig(section, c);
  std::vector<std::string> lines = root.problems();
  core::ConfigErrors errors;
  validate(c, errors);
  lines.insert(lines.end(), errors.lines().begin(), errors.lines().end());
  return lines;
}

TEST(PacketSize, BadMtuValuesAreRefusedNamingTheKey) {
  for (const char* bad : {"mtu_bytes = 100", "mtu_bytes = 1", "mtu_bytes = 70000", "mtu_bytes = -1",
                          "mtu_bytes = \"auto\""}) {
    const auto lines = mtuProblems(std::string("[network]\n") + bad + "\n");
    ASSERT_EQ(lines.size(), 1u) << bad;
    EXPECT_NE(lines[0].find("network.mtu_bytes"), std::string::npos) << lines[0];
  }
  for (const char* good :
       {"mtu_bytes = 0", "mtu_bytes = 400", "mtu_bytes = 1500", "mtu_bytes = 65507", ""}) {
    const auto lines = mtuProblems(std::string("[network]\n") + good + "\n");
    EXPECT_TRUE(lines.empty()) << good << ": " << (lines.empty() ? "" : lines[0]);
  }
}

// The camera's 1280x480 BGR frames over loopback with the default (auto) packet size: each
// frame is some 28 datagrams of 64 kB, and every byte arrives: the frame redrawn here from the
// number and capture time its code names is the frame received.
TEST(PacketSize, RawCameraFramesArriveWholeInPathSizedDatagrams) {
  core::FrameMailbox mailbox;
  auto clock = NodeClockServer::start("127.0.0.1", 0);
  ASSERT_TRUE(clock) << clock.error().message;
  NetworkConfig c;
  c.video_codec = VideoCodec::kRaw;
  c.video_port = 0;
  c.clock_port = (*clock)->port();
  c.node_video_port = 0;
  NetworkConfig sender_cfg = c;
  sender_cfg.video_port = 9;  // replaced once the headset's port is known
  auto probe = VideoSender::open(sender_cfg, 60);
  ASSERT_TRUE(probe) << probe.error().message;
  c.node_video_port = (*probe)->rtpPort();
  probe->reset();                          // free the node's ports for the real sender below
  const capture::SyntheticOptions camera;  // 1280x480, the camera's size
  auto source = NetworkSource::open(c, camera.width_px, camera.height_px, nullptr);
  ASSERT_TRUE(source) << source.error().message;
  c.video_port = (*source)->videoPort();
  auto sender = VideoSender::open(c, 60);
  ASSERT_TRUE(sender) << sender.error().message;
  EXPECT_GT((*sender)->mtuBytes(), 9000) << "auto on loopback";
  (*source)->start(mailbox);
  int whole = 0, received = 0;
  {
    Pump pump(**sender, 30, camera);
    core::StereoFrame got, expected;
    const auto deadline = std::chrono::steady_clock::now() + 8s;
    while (std::chrono::steady_clock::now() < deadline && whole < 10) {
      if (nextFrame(mailbox, got, 500ms) == 0) continue;
      ++received;
      ASSERT_EQ(got.width_px, camera.width_px);
      ASSERT_EQ(got.height_px, camera.height_px);
      const auto codes = capture::findFrameCodes(capture::viewOf(got));
      // The capture time is not checked here (test_network.cpp does): the first frames may come
      // while the shared clock's first estimate is still half a loaded round trip off.
      ASSERT_EQ(codes.size(), 2u) << "both eyes' codes readable";
      capture::drawSyntheticFrame(expected, camera, codes[0].code.frame_number,
                                  codes[0].code.capture_ns);
      ASSERT_EQ(got.sizeBytes(), expected.sizeBytes());
      if (std::memcmp(got.pixels.data(), expected.pixels.data(), got.sizeBytes()) == 0) ++whole;
    }
  }
  const auto st = (*source)->stats();
  (*source)->stop();
  EXPECT_GE(whole, 10) << received << " frames received; " << (*source)->hudLine();
  EXPECT_EQ(st.frames_without_time, 0u);
}

// One RFC 4175 payload: the extended sequence number, then a header per line, then the pixels.
std::vector<std::uint8_t> rawPayload(const std::vector<std::uint16_t>& line_bytes) {
  std::vector<std::uint8_t> p{0, 0};
  for (std::size_t i = 0; i < line_bytes.size(); ++i) {
    const bool more = i + 1 < line_bytes.size();
    const std::uint8_t head[6] = {static_cast<std::uint8_t>(line_bytes[i] >> 8),
                                  static_cast<std::uint8_t>(line_bytes[i]),
                                  0,
                                  static_cast<std::uint8_t>(i),
                                  more ? std::uint8_t{0x80} : std::uint8_t{0},
                                  0};
    p.insert(p.end(), head, head + 6);
  }
  for (auto n : line_bytes) p.insert(p.end(), n, std::uint8_t{7});
  return p;
}

TEST(RawFrameGuard, PayloadBytesAreTheLinesTheDepayloaderWrites) {
  using detail::rawPayloadPixelBytes;
  auto two = rawPayload({30, 60});
  EXPECT_EQ(rawPayloadPixelBytes(two.data(), two.size(), 3), std::optional<std::size_t>(90));
  EXPECT_EQ(rawPayloadPixelBytes(two.data(), two.size() - 10, 3), std::optional<std::size_t>(80))
      << "cut short: what is there";
  auto odd = rawPayload({31});
  EXPECT_EQ(rawPayloadPixelBytes(odd.data(), odd.size(), 3), std::nullopt)
      << "not whole pixels: refused";
  EXPECT_EQ(rawPayloadPixelBytes(two.data(), 7, 3), std::nullopt) << "no whole header";
  std::vector<std::uint8_t> endless(64, 0x80);  // every header says another follows
  EXPECT_EQ(rawPayloadPixelBytes(endless.data(), endless.size(), 3), std::nullopt);
  EXPECT_EQ(rawPayloadPixelBytes(nullptr, 0, 3), std::nullopt);
}

// Frames of 120 bytes in packets of 60: whole frames pass, a frame missing a packet (marker or
// not) is dropped and counted, and the next whole frame passes again.
TEST(RawFrameGuard, OnlyWholeFramesPass) {
  std::atomic<std::uint64_t> dropped{0};
  detail::RawFrameGuard guard(120, &dropped);
  const auto half = rawPayload({60});
  auto packet = [&](std::uint32_t ts, bool marker) {
    guard.notePacket(ts, marker, half.data(), half.size());
  };
  packet(1, false);
  packet(1, true);  // whole: pushed at its marker
  EXPECT_TRUE(guard.admitFrame());
  packet(2, false);  // its marker lost: the depayloader pushes it when frame 3 starts
  packet(3, false);
  EXPECT_FALSE(guard.admitFrame());
  packet(3, true);
  EXPECT_TRUE(guard.admitFrame());
  packet(4, true);  // its first packet lost
  EXPECT_FALSE(guard.admitFrame());
  EXPECT_EQ(dropped.load(), 2u);
  guard.reset();
  EXPECT_TRUE(guard.admitFrame()) << "after a flush nothing is pending";
}

// A payload the depayloader refuses leaves its marker unacted on, there and here: the frame goes
// on and is judged when it really ends. Verdicts no frame came out for are forgotten, oldest
// first, instead of piling up (a node sending only markers the depayloader refuses).
TEST(RawFrameGuard, RefusedPayloadsEndNoFrameAndTheBooksStayBounded) {
  std::atomic<std::uint64_t> dropped{0};
  detail::RawFrameGuard guard(120, &dropped);
  const auto half = rawPayload({60});
  const auto refused = rawPayload({31});
  guard.notePacket(1, false, half.data(), half.size());
  guard.notePacket(1, true, refused.data(), refused.size());  // no output from the depayloader
  guard.notePacket(1, true, half.data(), half.size());        // the frame's real end: whole
  EXPECT_TRUE(guard.admitFrame());
  for (std::uint32_t ts = 10; ts < 10'000; ++ts)
    guard.notePacket(ts, true, half.data(), half.size());
  int judged = 0;
  while (!guard.admitFrame()) ++judged;  // the short frames still on the books, then none
  EXPECT_LE(judged, 4) << "the books hold a few frames, not every one never pushed";
  EXPECT_GE(judged, 1);
}

// 64 kB datagrams through the impairment proxy (no impairment): each arrives whole, byte for
// byte, however many come in one burst (the proxy's socket buffers hold a raw frame's worth).
TEST(PacketSize, TheImpairmentProxyRelaysLargestDatagramsWhole) {
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  const int rcvbuf = 8 * 1024 * 1024;
  ::setsockopt(rx, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof(rcvbuf));
  socklen_t len = sizeof(a);
  ::getsockname(rx, reinterpret_cast<sockaddr*>(&a), &len);
  auto proxy = UdpImpairmentProxy::start("127.0.0.1", 0, "127.0.0.1", ntohs(a.sin_port));
  ASSERT_TRUE(proxy) << proxy.error().message;
  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to = a;
  to.sin_port = htons(static_cast<std::uint16_t>((*proxy)->listenPort()));
  constexpr int kDatagrams = 28;  // one raw 1280x480 frame
  std::vector<std::uint8_t> out(detail::kMaxUdpPayloadBytes);
  for (int i = 0; i < kDatagrams; ++i) {
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = static_cast<std::uint8_t>(i * 7 + j);
    ASSERT_EQ(::sendto(tx, out.data(), out.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)),
              static_cast<ssize_t>(out.size()))
        << std::strerror(errno);
  }
  std::vector<std::uint8_t> in(65536);
  int whole = 0;
  for (int i = 0; i < kDatagrams; ++i) {
    timeval timeout{2, 0};
    ::setsockopt(rx, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    const ssize_t n = ::recv(rx, in.data(), in.size(), 0);
    if (n < 0) break;
    ASSERT_EQ(n, static_cast<ssize_t>(out.size())) << "datagram " << i << " cut short";
    bool same = true;
    for (std::size_t j = 0; j < out.size() && same; ++j)
      same = in[j] == static_cast<std::uint8_t>(i * 7 + j);
    whole += same ? 1 : 0;
  }
  EXPECT_EQ(whole, kDatagrams);
  const auto counters = (*proxy)->counters();
  EXPECT_EQ(counters.received, static_cast<std::uint64_t>(kDatagrams));
  EXPECT_EQ(counters.forwarded, static_cast<std::uint64_t>(kDatagrams));
  ::close(tx);
  ::close(rx);
}

}  // namespace
}  // namespace periscope::network
