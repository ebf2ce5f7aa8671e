// tests/test_robotlink_safety.cpp — the safety path under hostile and concurrent conditions:
// RAPID server sessions under garbage bursts and many clients, rejects that name their seq and
// the client's resend, EGM session restart at seqno 0, foreign-address drops, one thread-safe
// owner of the EGM target (no torn pose), robot.address validation and visible link state.
#include <gtest/gtest.h>
#include <linux/capability.h>
#include <poll.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "robotlink/egm/udp_link.h"
#include "robotlink/src/socket_address.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/egm_codec.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/src/egm_sequence.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid_client.h"
#include "robotlink/rapid_message.h"
#include "robotlink/robot_link.h"
#include "robotlink/virtual_controller.h"
#include "test_support.h"

namespace periscope::robotlink {
namespace {

using core::Clock;

bool waitFor(const std::function<bool()>& pred, int timeout_ms = 5000) {
  const auto until = Clock::nowNs() + timeout_ms * core::kNsPerMs;
  while (Clock::nowNs() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

core::Pose startPose() {
  JointsRad q;
  const std::array<double, 6> deg{0, 0, 0, 0, -80, -180};
  for (std::size_t i = 0; i < 6; ++i) q[i] = core::degToRad(deg[i]);
  return core::Pose::fromTransform(irb140Forward(q), Clock::nowNs());
}

std::string holdLine(std::uint32_t seq) {
  RapidCommand h;
  h.kind = RapidCommand::Kind::kHold;
  h.seq = seq;
  RapidBuffer b;
  return std::string(b.data(), encodeCommand(h, b));
}

// Sends `line` and waits for one reply line; returns it decoded, or nullopt after timeout_ms.
std::optional<RapidReply> roundTrip(const tcp::Socket& s, tcp::LineReader& r,
                                    const std::string& line, int timeout_ms) {
  if (!tcp::sendAll(s, line)) return std::nullopt;
  if (r.next(s, timeout_ms) != tcp::LineReader::Event::kLine) return std::nullopt;
  auto d = decodeReply(r.line());
  if (!d.ok()) return std::nullopt;
  return d.value;
}

std::unique_ptr<VirtualController> startRapidSim() {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  auto sim = VirtualController::start(o);
  EXPECT_TRUE(sim) << (sim ? "" : sim.error().message);
  return sim ? std::move(*sim) : nullptr;
}

TEST(RapidServer, FreshSessionIsAckedPromptlyDespiteGarbageBurstAndOpenSessions) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  const int port = sim->rapidPort();
  // One valid session stays open (idle), one half-open (a partial line, never finished).
  auto idle = tcp::connect("127.0.0.1", port, 1000);
  ASSERT_TRUE(idle);
  tcp::LineReader idle_reader;
  ASSERT_TRUE(roundTrip(*idle, idle_reader, holdLine(1), 1000));
  auto half = tcp::connect("127.0.0.1", port, 1000);
  ASSERT_TRUE(half);
  ASSERT_TRUE(tcp::sendAll(*half, "P,2,300.0,0"));
  double worst_ms = 0;
  for (int run = 0; run < 20; ++run) {
    // A burst of 50 garbage connections: some close at once, some stay and keep sending.
    std::vector<tcp::Socket> garbage;
    for (int i = 0; i < 50; ++i) {
      auto g = tcp::connect("127.0.0.1", port, 1000);
      ASSERT_TRUE(g) << g.error().message;
      (void)tcp::sendAll(*g, "\x01\x02garbage,,,\n#########");
      if (i % 2 == 0) garbage.push_back(std::move(*g));
    }
    const auto t0 = Clock::nowNs();
    auto fresh = tcp::connect("127.0.0.1", port, 1000);
    ASSERT_TRUE(fresh) << fresh.error().message;
    tcp::LineReader reader;
    const auto reply = roundTrip(*fresh, reader, holdLine(1000 + run), 1000);
    ASSERT_TRUE(reply) << "run " << run << ": the fresh session was not answered within 1 s";
    EXPECT_EQ(reply->kind, RapidReply::Kind::kAck);
    EXPECT_EQ(reply->seq, 1000u + run);
    worst_ms = std::max(worst_ms, core::nsToMs(Clock::nowNs() - t0));
  }
  // The idle session is still served.
  EXPECT_TRUE(roundTrip(*idle, idle_reader, holdLine(7), 1000));
  std::printf("fresh session acked within %.1f ms worst of 20 runs (goal 100 ms)\n", worst_ms);
}

TEST(RapidServer, TwoHundredConcurrentClientsAreAllAcked) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  constexpr int kClients = 200;
  std::vector<tcp::Socket> clients;
  for (int i = 0; i < kClients; ++i) {
    auto c = tcp::connect("127.0.0.1", sim->rapidPort(), 3000);
    ASSERT_TRUE(c) << "client " << i << ": " << c.error().message;
    clients.push_back(std::move(*c));
  }
  for (int i = 0; i < kClients; ++i)
    ASSERT_TRUE(tcp::sendAll(clients[static_cast<std::size_t>(i)], holdLine(i + 1)));
  std::vector<tcp::LineReader> readers(kClients);
  int acked = 0;
  const auto until = Clock::nowNs() + 10 * core::kNsPerS;
  std::vector<bool> done(kClients, false);
  while (acked < kClients && Clock::nowNs() < until) {
    for (int i = 0; i < kClients; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (done[k]) continue;
      if (readers[k].next(clients[k], 0) != tcp::LineReader::Event::kLine) continue;
      const auto d = decodeReply(readers[k].line());
      done[k] = true;
      if (d.ok() && d.value.kind == RapidReply::Kind::kAck &&
          d.value.seq == static_cast<std::uint32_t>(i + 1))
        ++acked;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(acked, kClients);
}

TEST(RapidServer, RejectsNameTheSeqWheneverItCanBeRead) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  auto s = tcp::connect("127.0.0.1", sim->rapidPort(), 1000);
  ASSERT_TRUE(s);
  tcp::LineReader r;
  // Bad checksum, bad type, wrong field count: the seq field still reads as 42, 43, 44.
  auto bad_sum = roundTrip(*s, r, "H,42,000\n", 1000);
  ASSERT_TRUE(bad_sum);
  EXPECT_EQ(bad_sum->kind, RapidReply::Kind::kReject);
  EXPECT_EQ(bad_sum->reason, RapidReject::kBadChecksum);
  EXPECT_EQ(bad_sum->seq, 42u);
  std::string bad_type = "Q,43,";
  bad_type += std::to_string(rapidChecksum(bad_type) / 100) +
              std::to_string(rapidChecksum(bad_type) / 10 % 10) +
              std::to_string(rapidChecksum(bad_type) % 10) + "\n";
  auto t = roundTrip(*s, r, bad_type, 1000);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->reason, RapidReject::kBadType);
  EXPECT_EQ(t->seq, 43u);
  // No readable seq at all: the reject still comes, with seq 0, and the session lives.
  auto none = roundTrip(*s, r, "garbage\n", 1000);
  ASSERT_TRUE(none);
  EXPECT_EQ(none->kind, RapidReply::Kind::kReject);
  EXPECT_EQ(none->seq, 0u);
  auto ok = roundTrip(*s, r, holdLine(45), 1000);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->kind, RapidReply::Kind::kAck);
  EXPECT_EQ(rapidPeekSeq(std::span<const char>("P,77,x\n", 7)).value_or(0), 77u);
  EXPECT_FALSE(rapidPeekSeq(std::span<const char>("P,x7,1\n", 7)));
}

// A controller that rejects the first `rejects` commands as damaged (with the seq, or with an
// unreadable seq 0), then acks: the client must resend at once, never time out.
void rejectThenAck(bool name_seq) {
  auto listener = tcp::listen("127.0.0.1", 0);
  ASSERT_TRUE(listener);
  const int port = tcp::localPort(*listener);
  std::atomic<int> lines{0};
  std::atomic<bool> stop{false};
  std::thread controller([&] {
    tcp::Socket c;
    while (!stop && !c.valid()) {
      auto a = tcp::accept(*listener, 20);
      if (a && a->valid()) c = std::move(*a);
    }
    tcp::LineReader r;
    while (!stop) {
      if (r.next(c, 20) != tcp::LineReader::Event::kLine) continue;
      const auto cmd = decodeCommand(r.line());
      RapidReply reply;
      reply.seq = cmd.value.seq;
      if (lines.fetch_add(1) < 3) {
        reply.kind = RapidReply::Kind::kReject;
        reply.reason = RapidReject::kBadChecksum;
        if (!name_seq) reply.seq = 0;
      }
      RapidBuffer b;
      (void)tcp::sendAll(c, std::string_view(b.data(), encodeReply(reply, b)));
    }
  });
  RapidClientOptions o;
  o.port = port;
  o.reply_timeout_ms = 300;
  auto client = RapidClient::start(o, nullptr);
  ASSERT_TRUE(client);
  core::Pose p = startPose();
  ASSERT_TRUE((*client)->setTarget(p).ok());
  const auto t0 = Clock::nowNs();
  EXPECT_TRUE(waitFor([&] { return (*client)->stats().acked >= 1; }));
  const auto took_ms = core::nsToMs(Clock::nowNs() - t0);
  const auto st = (*client)->stats();
  EXPECT_EQ(st.rejected, 3u);
  EXPECT_EQ(st.resent, 3u);
  EXPECT_EQ(st.reply_timeouts, 0u) << "a reject must be answered by a resend, not a timeout";
  EXPECT_EQ(st.connects, 1u);
  std::printf("3 rejects then ack after %.1f ms (a timeout would be 300 ms each)\n", took_ms);
  client->reset();
  stop = true;
  controller.join();
}

TEST(RapidSession, ClientResendsAtOnceOnARejectThatNamesTheSeq) {
  rejectThenAck(true);
}

TEST(RapidSession, ClientResendsAtOnceOnARejectWithoutAReadableSeq) {
  rejectThenAck(false);
}

TEST(EgmSequence, SeqnoZeroAfterAHigherOneIsANewSession) {
  EgmSeqTracker t;
  std::uint32_t missed = 0;
  const core::TimestampNs t0 = 1'000'000'000;
  EXPECT_EQ(t.observe(1, t0, missed), EgmSeqVerdict::kNewSession);
  for (std::uint32_t s = 2; s <= 30; ++s) t.observe(s, t0 + s, missed);
  EXPECT_EQ(t.observe(0, t0 + 100, missed), EgmSeqVerdict::kNewSession);
  EXPECT_EQ(t.observe(1, t0 + 101, missed), EgmSeqVerdict::kNext);
  EXPECT_EQ(t.observe(1, t0 + 102, missed), EgmSeqVerdict::kStale);
  EgmSeqTracker w;  // wrapping from 2^32-1 to 0 is simply the next message
  w.observe(0xFFFFFFFFu, t0, missed);
  EXPECT_EQ(w.observe(0, t0 + 1, missed), EgmSeqVerdict::kNext);
}

// The robot-side emulator of these tests: EgmRobot datagrams from its own UDP socket, written
// with the codec from the robot's point of view, replies read back.
struct RobotEmulator {
  udp::Socket socket;
  net::SocketAddress to;
  EgmCodec codec;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};

  explicit RobotEmulator(int port, const std::string& host = "127.0.0.1") {
    auto s = udp::Socket::bind(host, 0);
    EXPECT_TRUE(s) << (s ? "" : s.error().message);
    if (s) socket = std::move(*s);
    to = *net::SocketAddress::numeric(host, port);
  }
  bool send(std::uint32_t seqno, const core::Pose& feedback) {
    EgmRobotMessage m;
    m.seqno = seqno;
    m.has_pose = true;
    m.feedback_position_mm = feedback.position_mm;
    m.feedback_orientation = feedback.orientation;
    return socket.send({buf.data(), codec.encodeRobot(m, buf)}, to);
  }
  // The reply to the last message, within timeout_ms.
  std::optional<EgmSensorMessage> reply(int timeout_ms) {
    if (!socket.waitReadable(timeout_ms)) return std::nullopt;
    net::SocketAddress from;
    const long n = socket.receive(buf, from);
    if (n < 0) return std::nullopt;
    WorkspaceBox any;
    any.min_mm = Eigen::Vector3d::Constant(-1e4);
    any.max_mm = Eigen::Vector3d::Constant(1e4);
    auto d = codec.decodeSensor({buf.data(), static_cast<std::size_t>(n)}, any);
    if (!d.ok()) return std::nullopt;
    return d.value;
  }
};

TEST(EgmServer, RestartAtSeqnoZeroIsAnsweredFromItsFirstMessage) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator robot((*server)->port());
  const core::Pose p = startPose();
  for (std::uint32_t s = 1; s <= 40; ++s) {
    ASSERT_TRUE(robot.send(s, p));
    ASSERT_TRUE(robot.reply(1000)) << "first session, seqno " << s;
  }
  // The robot restarts EGM within 0.2 s: seqno 0, 1, 2, ...
  int unanswered = 0;
  for (std::uint32_t s = 0; s < 30; ++s) {
    ASSERT_TRUE(robot.send(s, p));
    if (!robot.reply(1000)) ++unanswered;
  }
  EXPECT_EQ(unanswered, 0);
  const auto st = (*server)->stats();
  EXPECT_EQ(st.sessions, 2u);
  EXPECT_EQ(st.reordered, 0u);
}

TEST(EgmServer, DatagramsFromAForeignAddressAreDroppedAndCounted) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.2";  // the configured controller; the test speaks from 127.0.0.1
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator intruder((*server)->port());
  for (std::uint32_t s = 1; s <= 10; ++s) {
    ASSERT_TRUE(intruder.send(s, startPose()));
    EXPECT_FALSE(intruder.reply(30)) << "a foreign address was answered";
  }
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().foreign == 10; }));
  const auto st = (*server)->stats();
  EXPECT_EQ(st.replied, 0u);
  EXPECT_EQ(st.sessions, 0u);
  EXPECT_FALSE(st.foreign_last_address.empty());
  EgmServerOptions bad = so;
  bad.robot_address = "999.1.1.1";
  auto refused = EgmSensorServer::start(bad, nullptr);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("999.1.1.1"), std::string::npos);
}

// Targets from one thread, holds from three more, all at once: every reply is a whole pose
// (position and orientation from the same setTarget, or the latched hold pose), never torn.
TEST(EgmServer, TargetAndHoldFromManyThreadsNeverTearAPose) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  so.workspace.min_mm = Eigen::Vector3d::Constant(-5000);
  so.workspace.max_mm = Eigen::Vector3d::Constant(5000);
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  std::atomic<bool> stop{false};
  std::atomic<int> produced{0};
  // Target k: x = k mm, rotated k * 0.001 rad about z: each reply's angle must match its x.
  std::thread producer([&] {
    for (int k = 1; !stop; k = k % 3000 + 1, ++produced) {
      core::Pose t;
      t.position_mm = Eigen::Vector3d(k, 0, 500);
      t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(k * 0.001, Eigen::Vector3d::UnitZ()));
      t.time_ns = Clock::nowNs();
      ASSERT_TRUE((*server)->setTarget(t).ok());
    }
  });
  std::vector<std::thread> holders;
  for (int h = 0; h < 3; ++h)
    holders.emplace_back([&] {
      while (!stop) {
        (*server)->requestHold();
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    });
  RobotEmulator robot((*server)->port());
  core::Pose feedback;
  feedback.position_mm = Eigen::Vector3d(-1234, 0, 500);  // the hold pose: x = -1234, angle 0
  // On a busy machine the producer may not have run yet: both kinds of reply must have a chance.
  ASSERT_TRUE(test::waitUntil([&] { return produced > 100; }, std::chrono::seconds(10)));
  int replies = 0, torn = 0, held = 0;
  // 1500 messages, and more (a starved producer or holders) until both kinds were seen.
  for (std::uint32_t s = 1; s <= 1500 || (s <= 30000 && (held == 0 || held == replies)); ++s) {
    ASSERT_TRUE(robot.send(s, feedback));
    const auto r = robot.reply(1000);
    if (!r) continue;
    ++replies;
    if (std::abs(r->position_mm.x() + 1234) < 1e-6) {
      ++held;
      if (Eigen::AngleAxisd(r->orientation).angle() > 1e-6) ++torn;
      continue;
    }
    const double angle = Eigen::AngleAxisd(r->orientation).angle();
    if (std::abs(angle - r->position_mm.x() * 0.001) > 1e-6) ++torn;
  }
  stop = true;
  producer.join();
  for (auto& t : holders) t.join();
  EXPECT_EQ(torn, 0);
  EXPECT_GT(replies, 1400);
  EXPECT_GT(held, 0) << "the holds never showed up in a reply";
  EXPECT_LT(held, replies) << "the targets never showed up in a reply";
}

TEST(LinkState, RobotAddressIsValidatedAndNamedInTheError) {
  RobotConfig c;
  c.mode = RobotMode::kRapid;
  c.address = "999.1.1.1";
  auto r = resolveRobotAddress(c);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("robot.address = '999.1.1.1'"), std::string::npos)
      << r.error().message;
  auto link = openRobotLink(c, nullptr);
  ASSERT_FALSE(link);
  EXPECT_NE(link.error().message.find("999.1.1.1"), std::string::npos);
  c.address = "::1";
  auto v6 = resolveRobotAddress(c);
  ASSERT_TRUE(v6) << v6.error().message;
  EXPECT_EQ(*v6, "::1");
  c.address = "fe80::1%lo";  // link-local, with its interface
  ASSERT_TRUE(resolveRobotAddress(c)) << resolveRobotAddress(c).error().message;
  for (const std::string bad : {"1:2:3:zz::1", ":::1", "::1::2"}) {
    c.address = bad;
    auto r6 = resolveRobotAddress(c);
    ASSERT_FALSE(r6) << bad;
    EXPECT_NE(r6.error().message.find("robot.address = '" + bad + "' is not a valid IPv6"),
              std::string::npos)
        << r6.error().message;
  }
  c.address = "";
  ASSERT_FALSE(resolveRobotAddress(c));
  c.address = "no-such-host.invalid";
  auto unknown = resolveRobotAddress(c);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("'no-such-host.invalid' is neither"), std::string::npos)
      << unknown.error().message;
  c.address = "localhost";
  auto local = resolveRobotAddress(c);
  ASSERT_TRUE(local) << local.error().message;
  // The resolver's order (gai.conf) picks the family: either loopback is right.
  EXPECT_TRUE(local->rfind("127.", 0) == 0 || *local == "::1") << *local;
  c.address = "127.0.0.1";
  EXPECT_EQ(*resolveRobotAddress(c), "127.0.0.1");
}

TEST(LinkState, StatusLineShowsWhyTheLinkIsDownAndTheRetryCount) {
  // A port nobody listens on: take one, then close it.
  int port = 0;
  {
    auto l = tcp::listen("127.0.0.1", 0);
    ASSERT_TRUE(l);
    port = tcp::localPort(*l);
  }
  RobotConfig c;
  c.mode = RobotMode::kRapid;
  c.address = "127.0.0.1";
  c.rapid_port = port;
  c.reconnect_backoff_min_ms = 5;
  c.reconnect_backoff_max_ms = 10;
  auto link = openRobotLink(c, nullptr);
  ASSERT_TRUE(link) << link.error().message;
  ASSERT_TRUE(waitFor([&] {
    const std::string s = (*link)->statusLine();
    const auto i = s.find("retry ");
    return i != std::string::npos && i + 6 < s.size() && s[i + 6] >= '2' && s[i + 6] <= '9';
  })) << (*link)->statusLine();
  const std::string s = (*link)->statusLine();
  EXPECT_NE(s.find("DISCONNECTED"), std::string::npos) << s;
  EXPECT_NE(s.find("Connection refused"), std::string::npos) << s;
}

// Before the virtual controller completed a move there is no mean move time to report.
TEST(LinkState, StatusLineShowsNoMeanBeforeAnyMove) {
  RobotConfig c;
  c.mode = RobotMode::kSim;
  auto link = openRobotLink(c, nullptr);
  ASSERT_TRUE(link) << link.error().message;
  const std::string s = (*link)->statusLine();
  EXPECT_NE(s.find("moves 0 replaced 0 mean —"), std::string::npos) << s;
  EXPECT_EQ(s.find("mean 0 ms"), std::string::npos) << s;
}

TEST(LinkState, VirtualControllerStateIsReadLockFreeWhileItMoves) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  RapidClientOptions o;
  o.port = sim->rapidPort();
  auto client = RapidClient::start(o, nullptr);
  ASSERT_TRUE(client);
  std::atomic<bool> stop{false};
  std::atomic<int> bad{0};
  std::vector<std::thread> readers;
  for (int i = 0; i < 3; ++i)
    readers.emplace_back([&] {
      while (!stop) {
        const auto st = sim->state();
        // A torn snapshot would show a non-unit quaternion or joints that do not give the TCP.
        if (std::abs(st.tcp.orientation.norm() - 1.0) > 1e-9) ++bad;
        const auto T = irb140Forward(st.joints_rad);
        if ((T.translation() - st.tcp.position_mm).norm() > 1e-6) ++bad;
      }
    });
  core::Pose p = startPose();
  for (int k = 0; k < 200; ++k) {
    p.position_mm.x() += (k % 20 < 10 ? 0.5 : -0.5);
    p.time_ns = Clock::nowNs();
    ASSERT_TRUE((*client)->setTarget(p).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  stop = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(sim->state().commands_accepted, 10u);
}

// The reply thread's scheduling policy as the kernel reports it (/proc/self/task/*/stat field
// 41), found by the thread's name; -1 if no such thread.
int replyThreadPolicy() {
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    std::getline(comm, name);
    if (name != "egm-reply") continue;
    std::ifstream stat(task.path() / "stat");
    std::string line;
    std::getline(stat, line);
    std::istringstream rest(line.substr(line.rfind(')') + 2));  // after "pid (comm) "
    std::string field;
    for (int i = 3; i <= 41 && rest >> field; ++i) {
    }
    return std::stoi(field);
  }
  return -1;
}

// Drops CAP_SYS_NICE from the calling thread only (capabilities are per thread; threads it
// creates inherit its set), as for a process started without the right to real-time priority.
bool dropSysNiceOnThisThread() {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3]{};
  if (::syscall(SYS_capget, &header, data) != 0) return false;
  const unsigned bit = 1u << (CAP_SYS_NICE % 32);
  data[CAP_SYS_NICE / 32].effective &= ~bit;
  data[CAP_SYS_NICE / 32].permitted &= ~bit;
  return ::syscall(SYS_capset, &header, data) == 0;
}

TEST(EgmServer, ReplyThreadRunsSchedFifoWhenAllowedAndWarnsOnceWhenNot) {
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  spdlog::default_logger()->sinks().push_back(ring);
  const auto realtimeWarnings = [&] {
    int n = 0;
    for (const auto& line : ring->last_formatted())
      if (line.find("EGM reply thread: no real-time priority") != std::string::npos) ++n;
    return n;
  };
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  so.realtime_priority = 20;
  {
    // Allowed (this test runs as root or with CAP_SYS_NICE / an rtprio limit): SCHED_FIFO.
    rlimit rt{};
    ::getrlimit(RLIMIT_RTPRIO, &rt);
    __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3]{};
    ::syscall(SYS_capget, &header, data);
    const bool allowed =
        (data[CAP_SYS_NICE / 32].effective & (1u << (CAP_SYS_NICE % 32))) || rt.rlim_cur >= 20;
    auto server = EgmSensorServer::start(so, nullptr);
    ASSERT_TRUE(server) << server.error().message;
    RobotEmulator robot((*server)->port());
    ASSERT_TRUE(robot.send(1, startPose()));
    ASSERT_TRUE(robot.reply(2000));  // the thread is past its start-up
    if (allowed) {
      EXPECT_TRUE((*server)->stats().realtime);
      EXPECT_EQ(replyThreadPolicy(), SCHED_FIFO);
      EXPECT_EQ(realtimeWarnings(), 0);
    } else {
      std::printf("this process may not use SCHED_FIFO: only the fallback is checked\n");
    }
  }
  // Not allowed: no CAP_SYS_NICE and an rtprio limit of 0. The server runs at normal priority,
  // says so once, and answers every message.
  rlimit saved{};
  ::getrlimit(RLIMIT_RTPRIO, &saved);
  rlimit none = saved;
  none.rlim_cur = 0;
  ASSERT_EQ(::setrlimit(RLIMIT_RTPRIO, &none), 0);
  std::unique_ptr<EgmSensorServer> server;
  std::string error;
  std::thread unprivileged([&] {
    if (!dropSysNiceOnThisThread()) {
      error = "capset failed";
      return;
    }
    auto s = EgmSensorServer::start(so, nullptr);  // its reply thread inherits this thread's set
    if (s)
      server = std::move(*s);
    else
      error = s.error().message;
  });
  unprivileged.join();
  ::setrlimit(RLIMIT_RTPRIO, &saved);
  ASSERT_TRUE(server) << error;
  RobotEmulator robot(server->port());
  for (std::uint32_t s = 1; s <= 20; ++s) {
    ASSERT_TRUE(robot.send(s, startPose()));
    ASSERT_TRUE(robot.reply(2000)) << "seqno " << s;
  }
  EXPECT_FALSE(server->stats().realtime);
  EXPECT_EQ(replyThreadPolicy(), SCHED_OTHER);
  spdlog::default_logger()->flush();
  EXPECT_EQ(realtimeWarnings(), 1) << ring->last_formatted().size() << " lines captured, "
                                   << spdlog::default_logger()->sinks().size() << " sinks";
  server.reset();
  auto& sinks = spdlog::default_logger()->sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), ring), sinks.end());
}

// IPv6: both links and the virtual controller over the IPv6 loopback, as over 127.0.0.1.

TEST(Ipv6, SocketAddressesParseCompareAndPrint) {
  auto v4 = net::SocketAddress::numeric("127.0.0.1", 1025);
  auto v6 = net::SocketAddress::numeric("::1", 1025);
  auto mapped = net::SocketAddress::numeric("::ffff:127.0.0.1", 6511);
  ASSERT_TRUE(v4 && v6 && mapped);
  EXPECT_EQ(v4->family(), AF_INET);
  EXPECT_EQ(v6->family(), AF_INET6);
  EXPECT_EQ(v6->text(), "[::1]:1025");
  EXPECT_EQ(v4->text(), "127.0.0.1:1025");
  EXPECT_TRUE(v4->sameHost(*mapped)) << "a dual-stack socket's view of an IPv4 peer";
  EXPECT_FALSE(v4->sameHost(*v6));
  EXPECT_TRUE(v6->sameHost(*net::SocketAddress::numeric("0:0::1", 9)));
  EXPECT_FALSE(net::SocketAddress::numeric("::1", 70000));
  EXPECT_FALSE(net::SocketAddress::numeric("localhost", 1));  // names are resolved earlier
  auto bad = net::SocketAddress::numeric("::1::2", 1);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("'::1::2'"), std::string::npos);
}

TEST(Ipv6, RapidClientDrivesTheVirtualControllerOverIpv6Loopback) {
  VirtualControllerOptions vo;
  vo.bind_address = "::1";
  vo.rapid_port = 0;
  auto sim = VirtualController::start(vo);
  ASSERT_TRUE(sim) << sim.error().message;
  // Through the factory, as `periscope run` with robot.mode = rapid, robot.address = "::1".
  RobotConfig c;
  c.mode = RobotMode::kRapid;
  c.address = "::1";
  c.rapid_port = (*sim)->rapidPort();
  auto link = openRobotLink(c, nullptr);
  ASSERT_TRUE(link) << link.error().message;
  core::Pose p = startPose();
  for (int k = 0; k < 50 && (*sim)->state().commands_accepted < 5; ++k) {
    p.position_mm.x() += 1.0;
    p.time_ns = Clock::nowNs();
    ASSERT_TRUE((*link)->sendTarget(p).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(waitFor([&] { return (*sim)->state().commands_accepted >= 5; }))
      << (*link)->statusLine();
  EXPECT_NE((*link)->statusLine().find("connected"), std::string::npos) << (*link)->statusLine();
  (*link)->hold();
  EXPECT_TRUE(
      waitFor([&] { return (*link)->statusLine().find("rejected 0") != std::string::npos; }));
}

TEST(Ipv6, EgmServerAnswersTheVirtualRobotOverIpv6Loopback) {
  EgmServerOptions so;
  so.address = "::1";
  so.port = 0;
  so.robot_address = "::1";
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  VirtualControllerOptions vo;
  vo.protocol = VirtualControllerOptions::Protocol::kEgm;
  vo.bind_address = "::1";
  vo.egm_sensor_address = "::1";
  vo.egm_sensor_port = (*server)->port();
  auto sim = VirtualController::start(vo);
  ASSERT_TRUE(sim) << sim.error().message;
  core::Pose p = startPose();
  p.position_mm.z() -= 5.0;
  ASSERT_TRUE(waitFor([&] {
    p.time_ns = Clock::nowNs();
    (void)(*server)->setTarget(p);
    return (*sim)->state().egm_replies >= 50;
  })) << "replies "
      << (*sim)->state().egm_replies;
  const auto st = (*server)->stats();
  EXPECT_GE(st.replied, 50u);
  EXPECT_EQ(st.foreign, 0u);
  EXPECT_EQ((*sim)->state().egm_rejected, 0u);
  // Mixed families are refused at start with both addresses named.
  vo.bind_address = "127.0.0.1";
  auto mixed = VirtualController::start(vo);
  ASSERT_FALSE(mixed);
  EXPECT_NE(mixed.error().message.find("127.0.0.1"), std::string::npos) << mixed.error().message;
  EXPECT_NE(mixed.error().message.find("::1"), std::string::npos) << mixed.error().message;
}

TEST(Ipv6, EgmDatagramsFromAnotherIpv6AddressAreDroppedAndNamed) {
  EgmServerOptions so;
  so.address = "::1";
  so.port = 0;
  so.robot_address = "::2";  // the configured controller; the test speaks from ::1
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator intruder((*server)->port(), "::1");
  for (std::uint32_t s = 1; s <= 5; ++s) {
    ASSERT_TRUE(intruder.send(s, startPose()));
    EXPECT_FALSE(intruder.reply(30)) << "a foreign address was answered";
  }
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().foreign == 5; }));
  EXPECT_EQ((*server)->stats().replied, 0u);
  EXPECT_EQ((*server)->stats().foreign_last_address, "::1");
  // The configured controller itself is answered over IPv6.
  EgmServerOptions ok = so;
  ok.robot_address = "::1";
  auto answering = EgmSensorServer::start(ok, nullptr);
  ASSERT_TRUE(answering) << answering.error().message;
  RobotEmulator robot((*answering)->port(), "::1");
  ASSERT_TRUE(robot.send(1, startPose()));
  EXPECT_TRUE(robot.reply(2000));
}

}  // namespace
}  // namespace periscope::robotlink
