// tests/test_robotlink_safety.cpp — the safety path under hostile and concurrent conditions:
// one controlling RAPID session (others refused, seq never applied twice, the allowed client
// only), a watchdog only valid commands feed, rejects that name their seq and the client's
// resend, EGM session restart at seqno 0, foreign-address drops, one thread-safe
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
#include "robotlink/egm_codec.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/rapid_client.h"
#include "robotlink/rapid_message.h"
#include "robotlink/robot_link.h"
#include "robotlink/src/egm_sequence.h"
#include "robotlink/src/socket_address.h"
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

// stale_command_ms: long where a test's point is not the watchdog, so a slow connect burst on a
// loaded machine never lets a newcomer replace the session.
std::unique_ptr<VirtualController> startRapidSim(int stale_command_ms = 500) {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  o.stale_command_ms = stale_command_ms;
  auto sim = VirtualController::start(o);
  EXPECT_TRUE(sim) << (sim ? "" : sim.error().message);
  return sim ? std::move(*sim) : nullptr;
}

std::string poseLine(std::uint32_t seq, const Eigen::Vector3d& p_mm) {
  RapidCommand c;
  c.seq = seq;
  c.position_mm = p_mm;
  c.orientation = startPose().orientation;
  RapidBuffer b;
  return std::string(b.data(), encodeCommand(c, b));
}

// Reads one reply line within timeout_ms; nullopt if none came or it did not decode.
std::optional<RapidReply> readReply(const tcp::Socket& s, tcp::LineReader& r, int timeout_ms) {
  if (r.next(s, timeout_ms) != tcp::LineReader::Event::kLine) return std::nullopt;
  auto d = decodeReply(r.line());
  if (!d.ok()) return std::nullopt;
  return d.value;
}

// True once the peer has closed `s` (the lines before the close are skipped).
bool closedWithin(const tcp::Socket& s, tcp::LineReader& r, int timeout_ms) {
  const auto until = Clock::nowNs() + timeout_ms * core::kNsPerMs;
  while (Clock::nowNs() < until) {
    const auto ev = r.next(s, 20);
    if (ev == tcp::LineReader::Event::kClosed || ev == tcp::LineReader::Event::kError) return true;
  }
  return false;
}

// A reachable target 60 mm from where the sim starts.
Eigen::Vector3d nearbyTarget() {
  return startPose().position_mm + Eigen::Vector3d(0, 0, -60);
}

TEST(RapidServer, SessionIsServedPromptlyDespiteGarbageBurstsAndHalfOpenConnections) {
  auto sim = startRapidSim(60000);
  ASSERT_TRUE(sim);
  const int port = sim->rapidPort();
  auto session = tcp::connect("127.0.0.1", port, 1000);
  ASSERT_TRUE(session);
  tcp::LineReader reader;
  ASSERT_TRUE(roundTrip(*session, reader, holdLine(1), 1000));
  // A half-open connection (a partial line, never finished) is refused like any other.
  auto half = tcp::connect("127.0.0.1", port, 1000);
  ASSERT_TRUE(half);
  ASSERT_TRUE(tcp::sendAll(*half, "P,2,300.0,0"));
  double worst_ms = 0;
  for (int run = 0; run < 20; ++run) {
    // A burst of 50 garbage connections: some close at once, some stay and keep sending.
    std::vector<tcp::Socket> garbage;
    for (int i = 0; i < 50; ++i) {
      // 5 s: a SYN dropped while the server is starved is retried only after 1 s.
      auto g = tcp::connect("127.0.0.1", port, 5000);
      ASSERT_TRUE(g) << g.error().message;
      (void)tcp::sendAll(*g, "\x01\x02garbage,,,\n#########");
      if (i % 2 == 0) garbage.push_back(std::move(*g));
    }
    const auto t0 = Clock::nowNs();
    const auto reply = roundTrip(*session, reader, holdLine(1000 + run), 1000);
    ASSERT_TRUE(reply) << "run " << run << ": the session was not answered within 1 s";
    EXPECT_EQ(reply->kind, RapidReply::Kind::kAck);
    EXPECT_EQ(reply->seq, 1000u + run);
    worst_ms = std::max(worst_ms, core::nsToMs(Clock::nowNs() - t0));
  }
  tcp::LineReader half_reader;
  const auto refused = readReply(*half, half_reader, 1000);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->reason, RapidReject::kBusy);
  EXPECT_TRUE(closedWithin(*half, half_reader, 2000));
  EXPECT_TRUE(waitFor([&] { return sim->state().clients_refused == 1001; }))
      << sim->state().clients_refused << " of 1001 connections refused";
  EXPECT_EQ(sim->state().clients_accepted, 1u);
  std::printf("session acked within %.1f ms worst of 20 garbage bursts (goal 100 ms)\n", worst_ms);
}

// Was TwoHundredConcurrentClientsAreAllAcked: any connection could move the arm. Now 200 more
// clients, each sending a valid move, are all refused `busy` and closed; the arm never moves.
TEST(RapidServer, SecondSessionsAreRefusedBusyAndCannotMoveTheArm) {
  auto sim = startRapidSim(60000);
  ASSERT_TRUE(sim);
  auto a = tcp::connect("127.0.0.1", sim->rapidPort(), 3000);
  ASSERT_TRUE(a);
  tcp::LineReader a_reader;
  const auto held = roundTrip(*a, a_reader, holdLine(1), 1000);
  ASSERT_TRUE(held && held->kind == RapidReply::Kind::kAck);
  const Eigen::Vector3d start_mm = sim->state().tcp.position_mm;
  constexpr int kClients = 200;
  std::vector<tcp::Socket> clients;
  std::uint32_t a_seq = 1;
  for (int i = 0; i < kClients; ++i) {
    // A keeps commanding (a hold every 10 connections), as a live session does.
    if (i % 10 == 0) {
      ASSERT_TRUE(roundTrip(*a, a_reader, holdLine(++a_seq), 1000));
    }
    auto c = tcp::connect("127.0.0.1", sim->rapidPort(), 5000);
    ASSERT_TRUE(c) << "client " << i << ": " << c.error().message;
    (void)tcp::sendAll(*c, poseLine(static_cast<std::uint32_t>(i + 2), nearbyTarget()));
    clients.push_back(std::move(*c));
  }
  std::vector<tcp::LineReader> readers(kClients);
  int busy = 0, closed = 0;
  for (int i = 0; i < kClients; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto r = readReply(clients[k], readers[k], 5000);
    if (r && r->kind == RapidReply::Kind::kReject && r->reason == RapidReject::kBusy && r->seq == 0)
      ++busy;
    if (closedWithin(clients[k], readers[k], 5000)) ++closed;
  }
  EXPECT_EQ(busy, kClients);
  EXPECT_EQ(closed, kClients);
  const auto st = sim->state();
  EXPECT_EQ(st.commands_accepted, a_seq) << "only session A's holds were applied";
  EXPECT_EQ(st.clients_accepted, 1u);
  EXPECT_EQ(st.clients_refused, static_cast<std::uint64_t>(kClients));
  EXPECT_EQ(sim->lastRefusedClient().rfind("127.0.0.1:", 0), 0u) << sim->lastRefusedClient();
  EXPECT_LT((st.tcp.position_mm - start_mm).norm(), 1e-6) << "a refused client moved the arm";
  EXPECT_TRUE(roundTrip(*a, a_reader, holdLine(++a_seq), 1000)) << "session A is still served";
}

TEST(RapidServer, RepeatedOrOlderSeqIsAnsweredDuplicateAndNeverAppliedTwice) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  auto s = tcp::connect("127.0.0.1", sim->rapidPort(), 1000);
  ASSERT_TRUE(s);
  tcp::LineReader r;
  const Eigen::Vector3d first = nearbyTarget();
  const Eigen::Vector3d other = first + Eigen::Vector3d(30, 0, 0);
  const auto ok = roundTrip(*s, r, poseLine(5, first), 1000);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->kind, RapidReply::Kind::kAck);
  for (const std::uint32_t seq : {5u, 4u, 0u}) {
    const auto dup = roundTrip(*s, r, poseLine(seq, other), 1000);
    ASSERT_TRUE(dup) << seq;
    EXPECT_EQ(dup->kind, RapidReply::Kind::kReject) << seq;
    EXPECT_EQ(dup->reason, RapidReject::kDuplicate) << seq;
    EXPECT_EQ(dup->seq, seq);
  }
  const auto dup_hold = roundTrip(*s, r, holdLine(5), 1000);
  ASSERT_TRUE(dup_hold);
  EXPECT_EQ(dup_hold->reason, RapidReject::kDuplicate);
  auto st = sim->state();
  EXPECT_EQ(st.commands_accepted, 1u);
  EXPECT_EQ(st.commands_duplicate, 4u);
  EXPECT_EQ(st.moves_replaced, 0u) << "a duplicate replaced the waiting target";
  // The arm goes to the first target, never the duplicate's.
  ASSERT_TRUE(waitFor([&] { return sim->state().moves_completed >= 1; }));
  EXPECT_LT((sim->state().tcp.position_mm - first).norm(), 0.5);
  EXPECT_EQ(roundTrip(*s, r, poseLine(6, first), 1000)->kind, RapidReply::Kind::kAck);
  // A new session starts its own count: seq 1 is new there.
  s->close();
  auto again = tcp::connect("127.0.0.1", sim->rapidPort(), 1000);
  ASSERT_TRUE(again);
  tcp::LineReader r2;
  ASSERT_TRUE(waitFor([&] { return sim->state().clients_accepted == 2; }));
  const auto fresh = roundTrip(*again, r2, holdLine(1), 1000);
  ASSERT_TRUE(fresh);
  EXPECT_EQ(fresh->kind, RapidReply::Kind::kAck);
}

TEST(RapidServer, OnlyTheAllowedClientAddressIsServed) {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  o.allowed_client = "127.0.0.2";  // the configured PC; the test speaks from 127.0.0.1
  auto sim = VirtualController::start(o);
  ASSERT_TRUE(sim) << sim.error().message;
  auto s = tcp::connect("127.0.0.1", (*sim)->rapidPort(), 1000);
  ASSERT_TRUE(s);
  tcp::LineReader r;
  (void)tcp::sendAll(*s, poseLine(1, nearbyTarget()));
  const auto refused = readReply(*s, r, 1000);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->reason, RapidReject::kNotAllowed);
  EXPECT_TRUE(closedWithin(*s, r, 2000));
  const auto st = (*sim)->state();
  EXPECT_EQ(st.commands_accepted, 0u);
  EXPECT_EQ(st.clients_accepted, 0u);
  EXPECT_EQ(st.clients_refused, 1u);
  o.allowed_client = "not-an-address";
  auto bad = VirtualController::start(o);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("robot.sim.allowed_client 'not-an-address'"),
            std::string::npos)
      << bad.error().message;
}

// A newcomer is refused while the session commands the arm, and takes over only once the
// session has sent no valid command for stale_command_ms (its watchdog has held the arm); the
// old session is then closed.
TEST(RapidServer, NewSessionReplacesTheOldOnlyAfterItsWatchdogHeld) {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  o.stale_command_ms = 200;
  auto sim = VirtualController::start(o);
  ASSERT_TRUE(sim) << sim.error().message;
  const int port = (*sim)->rapidPort();
  auto a = tcp::connect("127.0.0.1", port, 1000);
  ASSERT_TRUE(a);
  tcp::LineReader ar;
  const auto last_valid_sent = Clock::nowNs();
  ASSERT_TRUE(roundTrip(*a, ar, poseLine(1, nearbyTarget()), 1000));
  int refusals = 0;
  core::TimestampNs admitted_ns = 0;
  for (int attempt = 0; attempt < 500 && admitted_ns == 0; ++attempt) {
    auto b = tcp::connect("127.0.0.1", port, 1000);
    ASSERT_TRUE(b);
    tcp::LineReader br;
    const auto reply = roundTrip(*b, br, holdLine(1), 2000);
    ASSERT_TRUE(reply);
    if (reply->kind == RapidReply::Kind::kAck) {
      admitted_ns = Clock::nowNs();
      break;
    }
    EXPECT_EQ(reply->reason, RapidReject::kBusy);
    ++refusals;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_NE(admitted_ns, 0) << "the newcomer never got in";
  EXPECT_GE(refusals, 1);
  EXPECT_GE(core::nsToMs(admitted_ns - last_valid_sent), 200.0)
      << "replaced before the old session's watchdog could hold";
  EXPECT_TRUE(closedWithin(*a, ar, 2000)) << "the replaced session was left open";
  EXPECT_EQ((*sim)->state().sessions_replaced, 1u);
}

// One 1.5 s MoveL, then no valid command: whatever else arrives (a connect every 150 ms that
// sends nothing, or garbage at 50 Hz on the session and from fresh connections), the watchdog
// holds the arm within stale_command_ms + 100 ms of the last valid command.
void expectWatchdogHoldsDespite(const std::function<void(int port, const tcp::Socket& s)>& noise) {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  o.stale_command_ms = 500;
  o.movel.min_ms = o.movel.max_ms = 1500;  // every MoveL takes 1.5 s
  auto sim = VirtualController::start(o);
  ASSERT_TRUE(sim) << sim.error().message;
  auto s = tcp::connect("127.0.0.1", (*sim)->rapidPort(), 1000);
  ASSERT_TRUE(s);
  tcp::LineReader r;
  const auto moved = roundTrip(*s, r, poseLine(1, nearbyTarget()), 1000);
  ASSERT_TRUE(moved && moved->kind == RapidReply::Kind::kAck);
  const auto until = Clock::nowNs() + 2 * core::kNsPerS;
  while (Clock::nowNs() < until && (*sim)->state().watchdog_stops == 0)
    noise((*sim)->rapidPort(), *s);
  ASSERT_TRUE(waitFor([&] { return (*sim)->state().watchdog_stops == 1; }))
      << "the noise kept the watchdog from holding the arm";
  const auto st = (*sim)->state();
  EXPECT_EQ(st.moves_completed, 0u) << "the move ran to its end";
  EXPECT_LE(st.watchdog_held_after_ms, 500.0 + 100.0);
  std::printf("watchdog held %.1f ms after the last valid command (limit 600 ms)\n",
              st.watchdog_held_after_ms);
}

TEST(RapidWatchdog, AConnectEvery150msDoesNotKeepTheArmMoving) {
  expectWatchdogHoldsDespite([](int port, const tcp::Socket&) {
    (void)tcp::connect("127.0.0.1", port, 1000);  // connected, nothing sent, closed
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  });
}

TEST(RapidWatchdog, GarbageAt50HzDoesNotKeepTheArmMoving) {
  expectWatchdogHoldsDespite([](int port, const tcp::Socket& session) {
    (void)tcp::sendAll(session, "garbage,,,\n");
    if (auto g = tcp::connect("127.0.0.1", port, 1000)) (void)tcp::sendAll(*g, "P,9,garbage\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  });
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

// While another session controls the arm the client is refused: it says why, counts it, and
// retries with its back-off; once that session is gone it gets in and its target is applied.
TEST(RapidSession, ClientNamesARefusedSessionAndGetsInOnceTheOtherIsGone) {
  auto sim = startRapidSim();
  ASSERT_TRUE(sim);
  auto other = tcp::connect("127.0.0.1", sim->rapidPort(), 1000);
  ASSERT_TRUE(other);
  tcp::LineReader other_reader;
  ASSERT_TRUE(roundTrip(*other, other_reader, holdLine(1), 1000));
  RapidClientOptions o;
  o.port = sim->rapidPort();
  o.backoff_min_ms = 10;
  o.backoff_max_ms = 40;
  auto client = RapidClient::start(o, nullptr);
  ASSERT_TRUE(client);
  core::Pose p = startPose();
  p.position_mm = nearbyTarget();
  ASSERT_TRUE((*client)->setTarget(p).ok());
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().refused >= 2; }));
  auto st = (*client)->stats();
  EXPECT_FALSE(st.connected);
  EXPECT_EQ(st.acked, 0u);
  EXPECT_NE(st.last_error.find("another client controls the arm (busy)"), std::string::npos)
      << st.last_error;
  EXPECT_EQ(sim->state().commands_accepted, 1u) << "the refused client's target was applied";
  other->close();
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked >= 1; }))
      << (*client)->stats().last_error;
  EXPECT_TRUE((*client)->stats().connected);
  EXPECT_GE(sim->state().commands_accepted, 2u);
}

// A controller that answers the first command `duplicate`, then acks: the client says so, counts
// it and sends the newest target again under the next seq (never waits for a timeout).
TEST(RapidSession, ClientResendsUnderTheNextSeqAfterADuplicate) {
  auto listener = tcp::listen("127.0.0.1", 0);
  ASSERT_TRUE(listener);
  std::atomic<bool> stop{false};
  std::vector<std::uint32_t> seqs;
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
      if (seqs.empty()) {
        reply.kind = RapidReply::Kind::kReject;
        reply.reason = RapidReject::kDuplicate;
      }
      seqs.push_back(cmd.value.seq);
      RapidBuffer b;
      (void)tcp::sendAll(c, std::string_view(b.data(), encodeReply(reply, b)));
    }
  });
  RapidClientOptions o;
  o.port = tcp::localPort(*listener);
  auto client = RapidClient::start(o, nullptr);
  ASSERT_TRUE(client);
  ASSERT_TRUE((*client)->setTarget(startPose()).ok());
  EXPECT_TRUE(waitFor([&] { return (*client)->stats().acked >= 1; }));
  const auto st = (*client)->stats();
  EXPECT_EQ(st.duplicates, 1u);
  EXPECT_EQ(st.reply_timeouts, 0u);
  client->reset();
  stop = true;
  controller.join();
  ASSERT_GE(seqs.size(), 2u);
  EXPECT_GT(seqs[1], seqs[0]) << "the resend reused the duplicate's seq";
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

// Another sender on the robot's own host, from another port: its seqno 0 (a "new session"), a
// far-ahead seqno and a hold-time pose are all dropped and counted; the robot's stream is still
// answered, in order, and only to the robot's port.
TEST(EgmServer, SpoofedDatagramsFromTheRobotsHostOnAnotherPortChangeNothing) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator robot((*server)->port());
  RobotEmulator spoofer((*server)->port());  // same host, its own port
  const core::Pose p = startPose();
  core::Pose elsewhere = p;
  elsewhere.position_mm += Eigen::Vector3d(100, 50, -100);  // inside the workspace
  std::uint32_t seq = 0;
  for (; seq < 10; ++seq) {
    ASSERT_TRUE(robot.send(seq, p));
    ASSERT_TRUE(robot.reply(1000)) << seq;
  }
  (*server)->requestHold();
  for (const std::uint32_t spoofed : {0u, seq + 40, seq + 3}) {
    ASSERT_TRUE(spoofer.send(spoofed, elsewhere));
    EXPECT_FALSE(spoofer.reply(50)) << "the spoofer was answered (seqno " << spoofed << ")";
  }
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().wrong_port == 3; }));
  for (; seq < 30; ++seq) {
    ASSERT_TRUE(robot.send(seq, p));
    const auto r = robot.reply(1000);
    ASSERT_TRUE(r) << "the robot's seqno " << seq << " went unanswered";
    EXPECT_LT((r->position_mm - p.position_mm).norm(), 1e-3) << "the hold took the spoofer's pose";
  }
  const auto st = (*server)->stats();
  EXPECT_EQ(st.sessions, 1u);
  EXPECT_EQ(st.reordered, 0u);
  EXPECT_EQ(st.replied, 30u);
  EXPECT_EQ(st.wrong_port, 3u);
  EXPECT_EQ(st.wrong_port_last.rfind("127.0.0.1:", 0), 0u) << st.wrong_port_last;
}

// A seqno far ahead from the pinned peer (a spoof with its source forged, or a glitch) starts a
// new session; it must not make the robot's own next messages "stale" and unanswered.
TEST(EgmServer, ASeqnoJumpFromThePinnedPeerIsANewSessionNotEverythingElseStale) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator robot((*server)->port());
  const core::Pose p = startPose();
  for (std::uint32_t s = 1; s <= 10; ++s) {
    ASSERT_TRUE(robot.send(s, p));
    ASSERT_TRUE(robot.reply(1000));
  }
  ASSERT_TRUE(robot.send(10 + 60, p));  // 60 ahead: within the old 64-message window
  ASSERT_TRUE(robot.reply(1000));
  int unanswered = 0;
  for (std::uint32_t s = 11; s <= 30; ++s) {
    ASSERT_TRUE(robot.send(s, p));
    if (!robot.reply(1000)) ++unanswered;
  }
  EXPECT_EQ(unanswered, 0) << "the jump made the robot's own messages stale";
  EXPECT_EQ((*server)->stats().reordered, 0u);
}

// A hold answers the robot's own pose, but never one outside the workspace: then it keeps the
// last valid pose it answered. A stale-target echo of such a pose is not sent at all.
TEST(EgmServer, AHoldNeverCarriesAPoseOutsideTheWorkspace) {
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  so.target_timeout_ms = 60000;  // the target stays fresh until the hold
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  RobotEmulator robot((*server)->port());
  core::Pose target = startPose();
  target.position_mm.z() -= 20;
  target.time_ns = Clock::nowNs();
  ASSERT_TRUE((*server)->setTarget(target).ok());
  core::Pose outside = startPose();
  outside.position_mm = Eigen::Vector3d(5000, 0, 500);  // beyond the default box (810 mm)
  ASSERT_TRUE(robot.send(1, startPose()));
  const auto first = robot.reply(1000);
  ASSERT_TRUE(first);
  EXPECT_LT((first->position_mm - target.position_mm).norm(), 1e-3);
  (*server)->requestHold();
  for (std::uint32_t s = 2; s <= 6; ++s) {
    ASSERT_TRUE(robot.send(s, outside));
    const auto r = robot.reply(1000);
    ASSERT_TRUE(r) << s;
    EXPECT_LT((r->position_mm - target.position_mm).norm(), 1e-3)
        << "the hold latched " << r->position_mm.transpose();
  }
  EXPECT_GE((*server)->stats().outside_feedback, 1u);
  // No target and no hold: the robot's own pose is echoed only when it is inside.
  EgmServerOptions echo = so;
  echo.target_timeout_ms = 1;
  auto echoing = EgmSensorServer::start(echo, nullptr);
  ASSERT_TRUE(echoing) << echoing.error().message;
  RobotEmulator robot2((*echoing)->port());
  ASSERT_TRUE(robot2.send(1, outside));
  EXPECT_FALSE(robot2.reply(100)) << "a pose outside the workspace was echoed";
  ASSERT_TRUE(robot2.send(2, startPose()));
  EXPECT_TRUE(robot2.reply(1000));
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
  vo.allowed_client = "::1";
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
