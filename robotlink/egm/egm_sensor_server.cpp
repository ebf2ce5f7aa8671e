// robotlink/egm/egm_sensor_server.cpp — the EGM reply thread: receive, track seqno, answer.
#include "robotlink/egm_sensor_server.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/latest_value.h"
#include "robotlink/egm/udp_link.h"
#include "robotlink/robot_telemetry.h"
#include "robotlink/src/egm_sequence.h"
#include "robotlink/src/state_snapshot.h"

namespace periscope::robotlink {
namespace {

// A rejection's reason and its detail, published as one value so that stats() never pairs one
// datagram's reason with another's detail.
struct RejectNote {
  EgmReject reason = EgmReject::kNone;
  const char* detail = "";  // a decoder's static sentence
};

struct Counters {
  std::atomic<std::uint64_t> received{0}, replied{0}, echoed{0}, missed{0}, reordered{0},
      superseded{0}, rejected{0}, sessions{0}, foreign{0}, wrong_port{0}, holds{0},
      outside_feedback{0};
  std::atomic<bool> realtime{false};
  StateSnapshot<RejectNote> last_reject;  // reply thread -> stats()
  std::atomic<std::int64_t> max_reply_ns{0};
};

void bump(std::atomic<std::uint64_t>& c, std::uint64_t by = 1) {
  c.fetch_add(by, std::memory_order_relaxed);
}

}  // namespace

struct EgmSensorServer::Impl {
  EgmServerOptions options;
  core::TelemetryStream* robot_state = nullptr;
  udp::Socket socket;
  // The newest target or hold request, from any thread; the reply thread only try-locks.
  struct TargetSlot {
    core::Pose pose;
    bool hold = false;  // before any target: the stale-target rule echoes the feedback
    std::uint64_t generation = 0;
  };
  std::mutex target_mutex;
  TargetSlot target;
  bool have_robot_address = false;
  net::SocketAddress robot_address;  // port unused: the session pins the port (ReplyLoop::peer)
  StateSnapshot<net::SocketAddress> foreign_last;     // reply thread -> stats()
  StateSnapshot<net::SocketAddress> wrong_port_last;  // reply thread -> stats()
  core::LatestValue<EgmFeedback> feedback;
  Counters counters;
  std::atomic<bool> stop{false};
  std::thread thread;
  core::TimestampNs start_ns = core::Clock::nowNs();

  void run();
  struct ReplyLoop;
};

EgmSensorServer::EgmSensorServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

core::Result<std::unique_ptr<EgmSensorServer>> EgmSensorServer::start(
    const EgmServerOptions& options, core::TelemetryStream* robot_state) {
  if (options.port < 0 || options.port > 65535)
    return core::Error{"robot EGM port " + std::to_string(options.port) + " is not 0..65535"};
  if (robot_state && robot_state->columnCount() != RobotStateRecord::kColumns.size())
    return core::Error{"robot_state telemetry stream has the wrong columns"};
  auto sock = udp::Socket::bind(options.address, options.port);
  if (!sock) return core::Error{"EGM server: " + sock.error().message};
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  if (!options.robot_address.empty()) {
    auto robot = net::SocketAddress::numeric(options.robot_address, 0);
    if (!robot)
      return core::Error{"EGM server: robot address '" + options.robot_address +
                         "' is not an IPv4 or IPv6 address"};
    impl->robot_address = *robot;
    impl->have_robot_address = true;
  }
  if (options.realtime_priority < 0 || options.realtime_priority > 99)
    return core::Error{"EGM server: realtime priority " +
                       std::to_string(options.realtime_priority) + " is not 0..99"};
  impl->robot_state = robot_state;
  impl->socket = std::move(*sock);
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  spdlog::info("EGM sensor server listening on {}",
               net::hostPort(options.address, raw->socket.port()));
  return std::unique_ptr<EgmSensorServer>(new EgmSensorServer(std::move(impl)));
}

EgmSensorServer::~EgmSensorServer() {
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
}

int EgmSensorServer::port() const {
  return impl_->socket.port();
}

core::Status EgmSensorServer::setTarget(const core::Pose& T_base_tool) {
  const auto& p = T_base_tool.position_mm;
  const auto& q = T_base_tool.orientation;
  if (!p.allFinite() || !q.coeffs().allFinite())
    return core::Error{"EGM target has a NaN or infinite value"};
  if (std::abs(q.norm() - 1.0) > kRapidQuaternionNormTolerance)
    return core::Error{"EGM target orientation is not a unit quaternion"};
  if (!insideWorkspace(p, impl_->options.workspace))
    return core::Error{"EGM target is outside the workspace box"};
  core::Pose t = T_base_tool;
  t.orientation.normalize();
  std::lock_guard lock(impl_->target_mutex);
  impl_->target.pose = t;
  impl_->target.hold = false;
  ++impl_->target.generation;
  return {};
}

void EgmSensorServer::requestHold() {
  std::lock_guard lock(impl_->target_mutex);
  impl_->target.hold = true;
  ++impl_->target.generation;
}

bool EgmSensorServer::takeFeedback(EgmFeedback& out) {
  return impl_->feedback.take(out);
}

EgmServerStats EgmSensorServer::stats() const {
  const auto& c = impl_->counters;
  EgmServerStats s;
  s.received = c.received.load();
  s.replied = c.replied.load();
  s.echoed = c.echoed.load();
  s.missed = c.missed.load();
  s.reordered = c.reordered.load();
  s.superseded = c.superseded.load();
  s.rejected = c.rejected.load();
  s.sessions = c.sessions.load();
  s.foreign = c.foreign.load();
  s.wrong_port = c.wrong_port.load();
  s.outside_feedback = c.outside_feedback.load();
  s.holds = c.holds.load();
  if (s.foreign > 0) s.foreign_last_address = impl_->foreign_last.read().host();
  if (s.wrong_port > 0) s.wrong_port_last = impl_->wrong_port_last.read().text();
  s.realtime = c.realtime.load();
  const RejectNote reject = c.last_reject.read();
  s.last_reject = reject.reason;
  s.last_reject_detail = reject.detail;
  s.max_reply_ns = c.max_reply_ns.load();
  return s;
}

// The reply thread's own state and its steps, in the order run() takes them: drain the socket,
// take the newest target, answer, then publish what came in. Nothing here allocates once the
// codec's messages have grown (tests/test_robotlink_egm_alloc.cpp).
struct EgmSensorServer::Impl::ReplyLoop {
  // The newest valid robot message of one drain.
  struct Received {
    EgmRobotMessage msg;
    net::SocketAddress from;
    core::TimestampNs receive_ns = 0;
  };

  Impl& server;
  Counters& counters = server.counters;
  EgmCodec codec;
  EgmSeqTracker tracker;
  std::array<std::uint8_t, kEgmMaxMessageBytes> in{};
  std::array<std::uint8_t, kEgmMaxMessageBytes> out{};
  TargetSlot newest;  // this thread's copy of the slot
  bool hold_latched = false;
  core::Pose hold_pose;
  bool have_last_valid = false;
  core::Pose last_valid;  // the newest pose answered that lies inside the workspace
  std::uint32_t reply_seqno = 0;
  bool foreign_warned = false;
  bool wrong_port_warned = false;
  // The session's peer: the robot's address and port, pinned by the message that started the
  // session and kept while it speaks (EgmSeqTracker::kSessionGapNs).
  bool pinned = false;
  net::SocketAddress peer;
  core::TimestampNs peer_last_ns = 0;

  explicit ReplyLoop(Impl& s) : server(s) {}

  // Reads every waiting datagram; true if one was a valid, in-sequence robot message, the
  // newest of which is left in `r`.
  bool drain(Received& r) {
    bool have_msg = false;
    for (;;) {
      net::SocketAddress src;
      const long n = server.socket.receive(in, src);
      if (n < 0) return have_msg;
      const core::TimestampNs now = core::Clock::nowNs();
      bump(counters.received);
      if (isForeign(src) || isOtherPort(src, now)) continue;
      auto decoded = n > static_cast<long>(in.size())
                         ? EgmDecoded<EgmRobotMessage>::rejectedFor(
                               EgmReject::kTooLarge, "datagram larger than 1400 bytes")
                         : codec.decodeRobot({in.data(), static_cast<std::size_t>(n)});
      if (!decoded.ok()) {
        // The note first: a reader that sees the count also sees its reason.
        counters.last_reject.publish({decoded.error.reason, decoded.error.detail});
        bump(counters.rejected);
        continue;
      }
      if (!inSequence(decoded.value.seqno, now)) continue;
      pinned = true;
      peer = src;
      peer_last_ns = now;
      if (have_msg) bump(counters.superseded);
      r.msg = decoded.value;
      r.from = src;
      r.receive_ns = now;
      have_msg = true;
    }
  }

  // A datagram from another host than the configured robot is counted and dropped.
  bool isForeign(const net::SocketAddress& src) {
    if (!server.have_robot_address || src.sameHost(server.robot_address)) return false;
    server.foreign_last.publish(src);
    bump(counters.foreign);
    if (!foreign_warned) {
      // Once: a flood of foreign datagrams must not become a flood of log lines.
      foreign_warned = true;
      spdlog::warn("EGM: dropping datagrams from {} (only robot address {} is answered)",
                   src.host(), server.options.robot_address);
    }
    return true;
  }

  // While a session speaks, a datagram from its host on another port (a second sender on the
  // controller's machine, or a spoofed source) is counted and dropped: it changes nothing.
  bool isOtherPort(const net::SocketAddress& src, core::TimestampNs now) {
    if (!pinned || now - peer_last_ns > EgmSeqTracker::kSessionGapNs) return false;
    if (src.sameHost(peer) && src.port() == peer.port()) return false;
    server.wrong_port_last.publish(src);
    bump(counters.wrong_port);
    if (!wrong_port_warned) {
      // Once, as for foreign addresses.
      wrong_port_warned = true;
      spdlog::warn("EGM: dropping datagrams from {}: the session of {} is pinned to its port",
                   src.text(), peer.text());
    }
    return true;
  }

  // Tracks the robot's seqno: false for a stale (reordered or repeated) message.
  bool inSequence(std::uint32_t seqno, core::TimestampNs now) {
    std::uint32_t missed = 0;
    const auto verdict = tracker.observe(seqno, now, missed);
    if (verdict == EgmSeqVerdict::kStale) {
      bump(counters.reordered);
      return false;
    }
    if (verdict == EgmSeqVerdict::kNewSession) bump(counters.sessions);
    if (missed) bump(counters.missed, missed);
    return true;
  }

  // Copies the slot if a producer is not holding it right now; else the previous copy serves.
  void takeNewestTarget() {
    std::unique_lock lock(server.target_mutex, std::try_to_lock);
    if (lock.owns_lock() && server.target.generation != newest.generation) {
      if (server.target.hold && !newest.hold) hold_latched = false;  // a new hold: latch again
      newest = server.target;
    }
  }

  bool inside(const Eigen::Vector3d& p_mm) const {
    return insideWorkspace(p_mm, server.options.workspace);
  }

  // What a hold answers: the robot's own pose of the first message after requestHold(), or,
  // if that one lies outside the workspace (or has no pose), the last valid pose answered.
  bool latchHold(const EgmRobotMessage& msg) {
    if (!hold_latched && msg.has_pose && inside(msg.feedback_position_mm)) {
      hold_pose.position_mm = msg.feedback_position_mm;
      hold_pose.orientation = msg.feedback_orientation;
      hold_latched = true;
    } else if (!hold_latched && have_last_valid) {
      if (msg.has_pose) bump(counters.outside_feedback);
      hold_pose = last_valid;
      hold_latched = true;
    }
    return hold_latched;  // false: joints only, or outside, and nothing valid answered yet
  }

  // Fills the reply's pose; false when nothing is safe to say, and the robot, unanswered,
  // times out and holds. Every pose answered lies inside the workspace.
  bool choosePose(const Received& r, EgmSensorMessage& reply) {
    const EgmRobotMessage& msg = r.msg;
    core::Pose answer;
    if (newest.hold) {
      if (!latchHold(msg)) return false;
      answer = hold_pose;
    } else if (r.receive_ns - newest.pose.time_ns <=
               server.options.target_timeout_ms * core::kNsPerMs) {
      answer = newest.pose;  // setTarget() checked the workspace
    } else {
      if (!msg.has_pose) return false;  // joints only and no target
      if (!inside(msg.feedback_position_mm)) {
        bump(counters.outside_feedback);
        return false;  // never echo a pose outside the workspace: unanswered, the robot holds
      }
      answer.position_mm = msg.feedback_position_mm;  // stale target: hold where the robot is
      answer.orientation = msg.feedback_orientation;
      bump(counters.echoed);
    }
    reply.position_mm = answer.position_mm;
    reply.orientation = answer.orientation;
    last_valid = answer;
    have_last_valid = true;
    return true;
  }

  void answer(const Received& r) {
    EgmSensorMessage reply;
    reply.seqno = ++reply_seqno;
    reply.tm_ms = static_cast<std::uint32_t>((r.receive_ns - server.start_ns) / core::kNsPerMs);
    if (!choosePose(r, reply)) return;
    const std::size_t len = codec.encodeSensor(reply, out);
    if (len == 0) return;
    // Counted before the send, taken back if it fails: a robot holding reply N then always reads
    // replied >= N from stats(); counting after the send let it read N - 1.
    counters.replied.fetch_add(1, std::memory_order_release);
    if (newest.hold) counters.holds.fetch_add(1, std::memory_order_release);
    if (!server.socket.send({out.data(), len}, r.from)) {
      counters.replied.fetch_sub(1, std::memory_order_relaxed);
      if (newest.hold) counters.holds.fetch_sub(1, std::memory_order_relaxed);
    }
    const core::DurationNs took = core::Clock::nowNs() - r.receive_ns;
    if (took > counters.max_reply_ns.load(std::memory_order_relaxed))
      counters.max_reply_ns.store(took, std::memory_order_relaxed);
  }

  // After the reply: the feedback mailbox and the robot_state telemetry stream.
  void publish(const Received& r) {
    const EgmRobotMessage& msg = r.msg;
    EgmFeedback fb;
    fb.receive_ns = r.receive_ns;
    fb.robot_time_ns = msg.robot_time_ns;
    fb.seqno = msg.seqno;
    fb.has_joints = msg.has_joints;
    fb.joints_rad = msg.feedback_joints_rad;
    fb.has_pose = msg.has_pose;
    fb.pose.position_mm = msg.feedback_position_mm;
    fb.pose.orientation = msg.feedback_orientation;
    fb.pose.time_ns = r.receive_ns;
    fb.rapid_state = msg.rapid_state;
    fb.mci_state = msg.mci_state;
    server.feedback.publish(fb);

    if (!server.robot_state || !msg.has_pose) return;
    RobotStateRecord rec;
    rec.time_ns = r.receive_ns;
    rec.position_mm = {msg.feedback_position_mm.x(), msg.feedback_position_mm.y(),
                       msg.feedback_position_mm.z()};
    rec.quaternion_wxyz = {msg.feedback_orientation.w(), msg.feedback_orientation.x(),
                           msg.feedback_orientation.y(), msg.feedback_orientation.z()};
    for (std::size_t i = 0; i < 6; ++i)
      rec.joints_deg[i] = core::radToDeg(msg.feedback_joints_rad[i]);
    server.robot_state->pushRecord(rec);
  }
};

void EgmSensorServer::Impl::run() {
  pthread_setname_np(pthread_self(), "egm-reply");  // ps, top, the allocation test
  if (options.realtime_priority > 0) {
    sched_param sp{};
    sp.sched_priority = options.realtime_priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (err == 0) {
      counters.realtime.store(true);
    } else {
      spdlog::warn(
          "EGM reply thread: no real-time priority ({}); running at normal priority (give the "
          "process CAP_SYS_NICE or an rtprio limit, or set robot.egm_realtime_priority = 0)",
          std::strerror(err));
    }
  }
  ReplyLoop loop(*this);
  ReplyLoop::Received received;
  while (!stop.load(std::memory_order_relaxed)) {
    if (!socket.waitReadable(20)) continue;
    // Keep only the newest valid robot message waiting in the socket.
    if (!loop.drain(received)) continue;
    // Reply first; bookkeeping after.
    loop.takeNewestTarget();
    loop.answer(received);
    loop.publish(received);
  }
}

}  // namespace periscope::robotlink
