// robotlink/virtual_controller/virtual_controller.cpp — the virtual IRC5: RAPID server, MoveL
// model, EGM robot.
#include "robotlink/virtual_controller.h"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "robotlink/egm/udp_link.h"
#include "robotlink/egm_codec.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/robotlink_config.h"
#include "robotlink/src/egm_sequence.h"
#include "robotlink/src/socket_address.h"
#include "robotlink/src/state_snapshot.h"

namespace periscope::robotlink {
namespace {

constexpr int kStateIkFailed = kRapidStateErrorBase + 1;  // no joint solution along the path

core::Pose toPose(const Eigen::Isometry3d& T, core::TimestampNs t) {
  return core::Pose::fromTransform(T, t);
}

}  // namespace

// The controlling RAPID session of the server thread: one at a time (docs/protocol.md
// "Sessions").
struct RapidSession {
  tcp::Socket socket;
  tcp::LineReader reader;
  net::SocketAddress peer;
  core::TimestampNs last_valid_ns = 0;  // the newest valid command; the accept until the first
  bool has_seq = false;
  std::uint32_t last_seq = 0;  // the newest seq applied in this session
};

struct VirtualController::Impl {
  VirtualControllerOptions options;
  tcp::Socket listener;
  int rapid_port = -1;  // bound port, fixed at start
  udp::Socket egm_socket;
  net::SocketAddress sensor;
  std::atomic<bool> stop{false};
  std::thread server_thread;
  std::thread motion_thread;
  core::TimestampNs start_ns = core::Clock::nowNs();
  std::ofstream log;  // motion thread

  // Server thread -> state(): counters only, as atomics.
  std::atomic<std::uint64_t> commands_accepted{0}, commands_rejected{0}, commands_duplicate{0},
      clients_accepted{0}, clients_refused{0}, sessions_replaced{0};
  std::atomic<std::uint8_t> last_reject{0};
  StateSnapshot<net::SocketAddress> last_refused;  // server thread -> state()
  net::SocketAddress allowed_client;               // port unused

  // The command hand-off between the server thread and the motion thread. Held only for
  // computation (IK, the MoveL model), never across a socket call or a disk write.
  std::mutex m;
  JointsRad q_shared{};  // the arm's joints as of the last motion tick (for IsReachable)
  bool has_pending = false;
  core::Pose pending;
  bool hold_requested = false;
  bool clear_error = false;  // a valid command clears a controller error
  core::TimestampNs last_command_ns = 0;
  bool moving = false;  // as of the last motion tick
  std::uint64_t moves_replaced = 0;

  // Motion thread only.
  VirtualControllerState s;
  JointsRad q{};
  bool active = false;
  core::Pose move_from, move_to;
  core::TimestampNs move_start_ns = 0;
  double move_duration_ms = 0;
  double move_sum_ms = 0;
  std::uint64_t moves_started = 0;
  EgmCodec egm_codec;
  EgmSeqTracker egm_tracker;
  std::array<std::uint8_t, kEgmMaxMessageBytes> egm_buf{};
  std::uint32_t egm_seqno = 0;
  JointsRad q_cmd{}, q_filt{};
  core::TimestampNs last_reply_ns = 0;
  bool egm_holding = true;

  // Motion thread -> state(): the arm and the motion counters, without a lock.
  StateSnapshot<VirtualControllerState> snapshot;

  void serve();
  void serveSession(RapidSession& session);
  void acceptAll(RapidSession& session);
  RapidReject admission(RapidSession& session, const net::SocketAddress& peer,
                        core::TimestampNs now);
  void refuse(tcp::Socket& c, const net::SocketAddress& peer, RapidReject why,
              const RapidSession& session);
  void motion();
  RapidReply handle(std::span<const char> line, RapidSession& session);
  bool applyPose(const RapidCommand& cmd, core::TimestampNs now, RapidReply& reply);
  void rapidStep(core::TimestampNs now);  // under m
  void egmStep(core::TimestampNs now);
};

VirtualController::VirtualController(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

core::Result<std::unique_ptr<VirtualController>> VirtualController::start(
    const VirtualControllerOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->q = jointsRad(options.start_joints_deg);
  if (!withinLimits(impl->q)) return core::Error{"sim start joints are outside the IRB140 limits"};
  impl->q_shared = impl->q;
  impl->s.joints_rad = impl->q;
  impl->s.tcp = toPose(irb140Forward(impl->q), core::Clock::nowNs());
  impl->snapshot.publish(impl->s);
  if (options.protocol == VirtualControllerOptions::Protocol::kRapid) {
    auto allowed = net::SocketAddress::numeric(options.allowed_client, 0);
    if (!allowed)
      return core::Error{"robot.sim.allowed_client '" + options.allowed_client +
                         "' is not a numeric IPv4 or IPv6 address"};
    impl->allowed_client = *allowed;
    auto l = tcp::listen(options.bind_address, options.rapid_port);
    if (!l) return core::Error{"sim RAPID server: " + l.error().message};
    impl->listener = std::move(*l);
    impl->rapid_port = tcp::localPort(impl->listener);
  } else {
    auto sa = net::SocketAddress::numeric(options.egm_sensor_address, options.egm_sensor_port);
    if (!sa) return core::Error{"sim EGM sensor address: " + sa.error().message};
    auto u = udp::Socket::bind(options.bind_address, 0);
    if (!u) return core::Error{"sim EGM socket: " + u.error().message};
    if (u->family() != sa->family())
      return core::Error{"sim EGM: bind address " + options.bind_address + " and sensor address " +
                         options.egm_sensor_address + " are not both IPv4 or both IPv6"};
    impl->egm_socket = std::move(*u);
    impl->sensor = *sa;
  }
  if (!options.tcp_log_file.empty()) {
    impl->log.open(options.tcp_log_file);
    if (!impl->log) return core::Error{"cannot write the sim TCP log " + options.tcp_log_file};
    impl->log.setf(std::ios::fixed);
    impl->log.precision(6);
  }
  Impl* raw = impl.get();
  if (impl->listener.valid()) impl->server_thread = std::thread([raw] { raw->serve(); });
  impl->motion_thread = std::thread([raw] { raw->motion(); });
  return std::unique_ptr<VirtualController>(new VirtualController(std::move(impl)));
}

VirtualController::~VirtualController() {
  impl_->stop.store(true);
  if (impl_->server_thread.joinable()) impl_->server_thread.join();
  if (impl_->motion_thread.joinable()) impl_->motion_thread.join();
}

int VirtualController::rapidPort() const {
  return impl_->rapid_port;
}

VirtualControllerState VirtualController::state() const {
  VirtualControllerState st = impl_->snapshot.read();
  st.commands_accepted = impl_->commands_accepted.load();
  st.commands_rejected = impl_->commands_rejected.load();
  st.last_reject = static_cast<RapidReject>(impl_->last_reject.load());
  st.commands_duplicate = impl_->commands_duplicate.load();
  st.clients_accepted = impl_->clients_accepted.load();
  st.clients_refused = impl_->clients_refused.load();
  st.sessions_replaced = impl_->sessions_replaced.load();
  return st;
}

std::string VirtualController::lastRefusedClient() const {
  return impl_->clients_refused.load() > 0 ? impl_->last_refused.read().text() : std::string();
}

RapidReply VirtualController::Impl::handle(std::span<const char> line, RapidSession& session) {
  const auto decoded = decodeCommand(line);
  RapidReply reply;
  // A reject names the message's seq whenever it can be read, so the client resends at once.
  reply.seq = decoded.ok() ? decoded.value.seq : rapidPeekSeq(line).value_or(decoded.value.seq);
  const auto reject = [&](RapidReject why) {
    reply.kind = RapidReply::Kind::kReject;
    reply.reason = why;
    reply.has_pose = false;
    commands_rejected.fetch_add(1);
    if (why == RapidReject::kDuplicate) commands_duplicate.fetch_add(1);
    last_reject.store(static_cast<std::uint8_t>(why));
    return reply;
  };
  if (!decoded.ok()) return reject(decoded.error.reason);
  const RapidCommand& cmd = decoded.value;
  // Within a session seq must increase: a repeat or an older line is never applied again.
  if (session.has_seq && !rapidSeqIsNewer(cmd.seq, session.last_seq))
    return reject(RapidReject::kDuplicate);
  // An ack carries the arm's measured flange pose as of now, as TCPconnection.mod's CRobT.
  const core::Pose measured = snapshot.read().tcp;
  reply.has_pose = true;
  reply.position_mm = measured.position_mm;
  reply.orientation = measured.orientation;
  const core::TimestampNs now = core::Clock::nowNs();
  if (cmd.kind == RapidCommand::Kind::kHold) {
    std::lock_guard lock(m);
    hold_requested = true;
    has_pending = false;
    last_command_ns = now;
    reply.state_code = kRapidStateHolding;
  } else {
    if (!insideWorkspace(cmd.position_mm, options.workspace))
      return reject(RapidReject::kOutOfWorkspace);
    if (!applyPose(cmd, now, reply)) return reject(RapidReject::kUnreachable);
  }
  // Only a valid, applied command feeds the watchdog and the session's seq.
  session.has_seq = true;
  session.last_seq = cmd.seq;
  session.last_valid_ns = now;
  commands_accepted.fetch_add(1);
  return reply;
}

// A pose inside the workspace: queued for the motion thread if the arm can reach it
// (IsReachable: CalcJointT from the current configuration); false if it cannot.
bool VirtualController::Impl::applyPose(const RapidCommand& cmd, core::TimestampNs now,
                                        RapidReply& reply) {
  core::Pose target;
  target.position_mm = cmd.position_mm;
  target.orientation = cmd.orientation;
  target.time_ns = now;
  JointsRad q_now;
  {
    std::lock_guard lock(m);
    q_now = q_shared;
  }
  if (!irb140NearestSolution(target.transform(), q_now)) return false;
  std::lock_guard lock(m);
  if (has_pending) ++moves_replaced;
  pending = target;
  has_pending = true;
  hold_requested = false;
  clear_error = true;
  last_command_ns = now;
  reply.state_code = moving || has_pending ? kRapidStateMoving : kRapidStateHolding;
  return true;
}

void VirtualController::Impl::serve() {
  // One controlling session at a time; every other connection is refused with a reject line
  // and closed at once, so a stranger, an idle socket or a garbage sender never reaches the arm
  // and never delays the session. Only the session's valid commands feed the watchdog.
  RapidSession session;
  while (!stop.load()) {
    std::array<pollfd, 2> fds{{{listener.fd(), POLLIN, 0},
                               {session.socket.valid() ? session.socket.fd() : -1, POLLIN, 0}}};
    if (::poll(fds.data(), fds.size(), 20) <= 0) continue;
    // The session first: a client that closed and reconnects at once is let in again.
    if (fds[1].revents != 0) serveSession(session);
    if (fds[0].revents != 0) acceptAll(session);
  }
  // Listener first: a client reconnecting now is refused instead of landing in the backlog.
  listener.close();
  session.socket.close();
}

// Answers every line the session has buffered; closes it when the peer went or stopped reading.
void VirtualController::Impl::serveSession(RapidSession& session) {
  for (;;) {
    const auto ev = session.reader.next(session.socket, 0);
    if (ev == tcp::LineReader::Event::kTimeout) return;  // nothing more buffered
    if (ev != tcp::LineReader::Event::kLine) break;
    const RapidReply reply = handle(session.reader.line(), session);
    RapidBuffer buf;
    const std::size_t len = encodeReply(reply, buf);
    if (!tcp::sendNow(session.socket, std::string_view(buf.data(), len))) break;
  }
  spdlog::info("sim: RAPID session from {} ended", session.peer.text());
  session.socket.close();
}

void VirtualController::Impl::acceptAll(RapidSession& session) {
  for (;;) {  // every connection waiting in the backlog
    net::SocketAddress peer;
    auto c = tcp::accept(listener, 0, &peer);
    if (!c) {
      spdlog::warn("sim: {}", c.error().message);
      return;
    }
    if (!c->valid()) return;
    const core::TimestampNs now = core::Clock::nowNs();
    if (const RapidReject why = admission(session, peer, now); why != RapidReject::kNone) {
      refuse(*c, peer, why, session);
      continue;
    }
    if (session.socket.valid()) {
      sessions_replaced.fetch_add(1);
      spdlog::warn("sim: RAPID session from {} replaced by {}: no valid command for {} ms",
                   session.peer.text(), peer.text(), core::nsToMs(now - session.last_valid_ns));
    }
    session = RapidSession{};
    session.socket = std::move(*c);
    session.peer = peer;
    session.last_valid_ns = now;
    clients_accepted.fetch_add(1);
    spdlog::info("sim: RAPID session from {}", peer.text());
  }
}

// Who may start a session now: the configured client, and only once the current session is
// closed or its watchdog has held the arm (no valid command for stale_command_ms).
RapidReject VirtualController::Impl::admission(RapidSession& session,
                                               const net::SocketAddress& peer,
                                               core::TimestampNs now) {
  if (!peer.sameHost(allowed_client)) return RapidReject::kNotAllowed;
  if (!session.socket.valid()) return RapidReject::kNone;
  // Its close may be waiting unread behind this connect.
  pollfd p{session.socket.fd(), POLLIN, 0};
  if (::poll(&p, 1, 0) > 0) serveSession(session);
  if (!session.socket.valid()) return RapidReject::kNone;
  const bool held = now - session.last_valid_ns > options.stale_command_ms * core::kNsPerMs;
  return held ? RapidReject::kNone : RapidReject::kBusy;
}

// One reject line (seq 0: the refused client sent nothing that counts), then closed. Logged
// with the address at the 1st, 2nd, 4th, 8th... refusal, so a connect flood never floods the log.
void VirtualController::Impl::refuse(tcp::Socket& c, const net::SocketAddress& peer,
                                     RapidReject why, const RapidSession& session) {
  // Counted first: whoever sees the reject line or the close also sees the count.
  last_refused.publish(peer);
  const std::uint64_t n = clients_refused.fetch_add(1) + 1;
  RapidReply reply;
  reply.kind = RapidReply::Kind::kReject;
  reply.reason = why;
  RapidBuffer buf;
  (void)tcp::sendNow(c, std::string_view(buf.data(), encodeReply(reply, buf)));
  ::shutdown(c.fd(), SHUT_WR);
  c.close();
  if ((n & (n - 1)) != 0) return;
  if (why == RapidReject::kBusy)
    spdlog::warn(
        "sim: refused RAPID connection from {}: the session from {} controls the arm "
        "({} refused so far)",
        peer.text(), session.peer.text(), n);
  else
    spdlog::warn(
        "sim: refused RAPID connection from {}: only {} is accepted "
        "(robot.sim.allowed_client; {} refused so far)",
        peer.text(), options.allowed_client, n);
}

void VirtualController::Impl::rapidStep(core::TimestampNs now) {
  if (clear_error) {
    if (s.state_code >= kRapidStateErrorBase) s.state_code = kRapidStateHolding;
    clear_error = false;
  }
  s.moves_replaced = moves_replaced;
  if (hold_requested) {
    active = false;
    hold_requested = false;
  }
  if ((active || has_pending) &&
      now - last_command_ns > options.stale_command_ms * core::kNsPerMs) {
    active = false;
    has_pending = false;
    ++s.watchdog_stops;
    s.watchdog_held_after_ms = core::nsToMs(now - last_command_ns);
  }
  if (active) {
    const double t = core::nsToMs(now - move_start_ns) / move_duration_ms;
    const core::Pose p = core::interpolate(move_from, move_to, moveLProgress(t));
    const auto sol = irb140NearestSolution(p.transform(), q);
    if (!sol) {
      active = false;
      has_pending = false;
      s.state_code = kStateIkFailed;
    } else {
      q = *sol;
      if (t >= 1.0) {
        active = false;
        ++s.moves_completed;
      }
    }
  }
  // fine: the next move starts once this one is done; fly-by: once inside the zone (and the
  // move loop's WaitTime has passed), cutting the corner from wherever the TCP is.
  const double since_start_ms = moves_started == 0 ? 1e9 : core::nsToMs(now - move_start_ns);
  if (has_pending && active &&
      moveLMayStartNext(options.movel, false, since_start_ms, move_from, move_to,
                        toPose(irb140Forward(q), now))) {
    active = false;
    ++s.moves_blended;
  }
  if (!active && has_pending &&
      moveLMayStartNext(options.movel, true, since_start_ms, move_from, move_to, move_to)) {
    move_from = toPose(irb140Forward(q), now);
    move_to = pending;
    has_pending = false;
    move_duration_ms = moveLDurationMs(options.movel, move_from, move_to);
    move_start_ns = now;
    active = true;
    ++moves_started;
    move_sum_ms += move_duration_ms;
    s.move_min_ms =
        moves_started == 1 ? move_duration_ms : std::min(s.move_min_ms, move_duration_ms);
    s.move_max_ms = std::max(s.move_max_ms, move_duration_ms);
    s.move_mean_ms = move_sum_ms / static_cast<double>(moves_started);
  }
  if (s.state_code < kRapidStateErrorBase)
    s.state_code = active ? kRapidStateMoving : kRapidStateHolding;
  moving = active;
}

void VirtualController::Impl::egmStep(core::TimestampNs now) {
  // Motion-thread state only: no lock, so a slow send never holds anything.
  const double dt_s = options.tick_ms / 1000.0;
  const double alpha = 1.0 - std::exp(-dt_s * 2.0 * core::kPi * options.egm_filter_hz);
  const auto& limits = irb140Limits();
  EgmRobotMessage msg;
  msg.seqno = ++egm_seqno;
  msg.tm_ms = static_cast<std::uint32_t>((now - start_ns) / core::kNsPerMs);
  msg.has_joints = true;
  msg.feedback_joints_rad = q;
  msg.has_pose = true;
  msg.feedback_position_mm = s.tcp.position_mm;
  msg.feedback_orientation = s.tcp.orientation;
  msg.robot_time_ns = now - start_ns;
  msg.motor_state = EgmMotorState::kOn;
  msg.mci_state = EgmMciState::kRunning;
  msg.rapid_state = EgmRapidState::kRunning;
  const std::size_t len = egm_codec.encodeRobot(msg, egm_buf);
  if (len > 0 && egm_socket.send({egm_buf.data(), len}, sensor)) ++s.egm_sent;

  bool have = false;
  EgmSensorMessage newest;
  net::SocketAddress from;
  long n;
  while ((n = egm_socket.receive(egm_buf, from)) >= 0) {
    const auto d = n > static_cast<long>(egm_buf.size())
                       ? EgmDecoded<EgmSensorMessage>::rejectedFor(
                             EgmReject::kTooLarge, "datagram larger than 1400 bytes")
                       : egm_codec.decodeSensor({egm_buf.data(), static_cast<std::size_t>(n)},
                                                options.workspace);
    std::uint32_t missed = 0;
    if (!d.ok()) {
      ++s.egm_rejected;
    } else if (egm_tracker.observe(d.value.seqno, now, missed) != EgmSeqVerdict::kStale) {
      newest = d.value;
      have = true;
    }
  }
  if (have) {
    core::Pose target;
    target.position_mm = newest.position_mm;
    target.orientation = newest.orientation;
    if (const auto sol = irb140NearestSolution(target.transform(), q)) {
      q_cmd = *sol;
      last_reply_ns = now;
      ++s.egm_replies;
    } else {
      ++s.egm_rejected;
    }
  }
  const bool timed_out = now - last_reply_ns > options.egm_timeout_ms * core::kNsPerMs;
  if (timed_out) {
    if (!egm_holding) ++s.egm_holds;
    egm_holding = true;
    q_filt = q;  // EGM_STOP_HOLD: stay where we are
    q_cmd = q;
    s.state_code = kRapidStateHolding;
  } else {
    egm_holding = false;
    double moved = 0;
    for (std::size_t i = 0; i < 6; ++i) {
      q_filt[i] += alpha * (q_cmd[i] - q_filt[i]);
      const double step = limits.max_speed_rad_s[i] * dt_s;
      const double dq = std::clamp(q_filt[i] - q[i], -step, step);
      q[i] = std::clamp(q[i] + dq, limits.min_rad[i], limits.max_rad[i]);
      moved = std::max(moved, std::abs(dq));
    }
    s.state_code = moved > 1e-6 ? kRapidStateMoving : kRapidStateHolding;
  }
}

void VirtualController::Impl::motion() {
  const core::DurationNs tick_ns = options.tick_ms * core::kNsPerMs;
  q_cmd = q;
  q_filt = q;
  core::TimestampNs next = core::Clock::nowNs();

  while (!stop.load()) {
    next += tick_ns;
    core::TimestampNs now = core::Clock::nowNs();
    if (next < now - 10 * tick_ns) next = now;  // fell far behind (a loaded machine): catch up
    core::Clock::sleepUntilNs(next);
    now = core::Clock::nowNs();

    if (options.protocol == VirtualControllerOptions::Protocol::kRapid) {
      std::lock_guard lock(m);
      rapidStep(now);
      q_shared = q;
    } else {
      egmStep(now);
    }
    s.joints_rad = q;
    s.tcp = toPose(irb140Forward(q), now);
    snapshot.publish(s);
    if (log.is_open()) {
      const auto& p = s.tcp.position_mm;
      const auto& o = s.tcp.orientation;
      // "+ 0.0" prints -0.0 as 0.000000.
      log << core::nsToS(now - start_ns) << ' ' << p.x() + 0.0 << ' ' << p.y() + 0.0 << ' '
          << p.z() + 0.0 << ' ' << o.w() + 0.0 << ' ' << o.x() + 0.0 << ' ' << o.y() + 0.0 << ' '
          << o.z() + 0.0 << '\n';
    }
  }
  if (log.is_open()) log.flush();
}

}  // namespace periscope::robotlink
