// robotlink/rapid/rapid_client.cpp — RAPID-socket session: seq, one in flight, timeouts.
#include "robotlink/rapid_client.h"

#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/latest_value.h"
#include "core/realtime_thread.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/robot_telemetry.h"

namespace periscope::robotlink {

struct TargetSlot {
  RapidCommand command;  // seq unused here; kind kPose or kHold
  std::uint64_t generation = 0;
};

struct RapidClient::Impl {
  RapidClientOptions options;
  core::TelemetryStream* commands = nullptr;
  // The newest target or hold, from any thread. Held only to copy the slot, never across I/O.
  std::mutex target_mutex;
  TargetSlot target;
  std::uint64_t generation = 0;
  // An eventfd the producers signal after each new target or hold, so the idle client thread
  // sends at once instead of on its next poll timeout. Owned here; closed in the destructor.
  int wake_fd = -1;
  std::atomic<bool> stop{false};
  mutable std::mutex stats_mutex;  // stats only; never taken by the producer
  RapidClientStats stats;
  // Client thread -> takeFeedback(): the measured pose of the newest ack that carried one.
  core::LatestValue<core::Pose> feedback;
  std::thread thread;

  ~Impl() {
    if (wake_fd >= 0) ::close(wake_fd);
  }
  void run();
  struct Session;
  void wake() const {
    const std::uint64_t one = 1;
    // A full counter (never in practice) still leaves the fd readable: nothing is lost.
    [[maybe_unused]] const auto n = ::write(wake_fd, &one, sizeof(one));
  }
  bool sleepInterruptible(int ms) {
    const core::TimestampNs until = core::Clock::nowNs() + ms * core::kNsPerMs;
    while (!stop.load(std::memory_order_relaxed)) {
      const core::TimestampNs now = core::Clock::nowNs();
      if (now >= until) return true;
      core::Clock::sleepUntilNs(std::min(until, now + 5 * core::kNsPerMs));
    }
    return false;
  }
  template <class F>
  void updateStats(F&& f) {
    std::lock_guard lock(stats_mutex);
    f(stats);
  }
};

RapidClient::RapidClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

core::Result<std::unique_ptr<RapidClient>> RapidClient::start(const RapidClientOptions& options,
                                                              core::TelemetryStream* commands) {
  if (options.port < 1 || options.port > 65535)
    return core::Error{"robot RAPID port " + std::to_string(options.port) + " is not 1..65535"};
  if (options.reply_timeout_ms < 1 || options.connect_timeout_ms < 1)
    return core::Error{"robot RAPID timeouts must be at least 1 ms"};
  if (commands && commands->columnCount() != CommandRecord::kColumns.size())
    return core::Error{"commands telemetry stream has the wrong columns"};
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->commands = commands;
  impl->wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (impl->wake_fd < 0)
    return core::Error{std::string("robot link: eventfd: ") + std::strerror(errno)};
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<RapidClient>(new RapidClient(std::move(impl)));
}

RapidClient::~RapidClient() {
  impl_->stop.store(true);
  impl_->wake();
  if (impl_->thread.joinable()) impl_->thread.join();
}

core::Status RapidClient::setTarget(const core::Pose& T_base_tool) {
  const auto& p = T_base_tool.position_mm;
  const auto& q = T_base_tool.orientation;
  if (!p.allFinite() || !q.coeffs().allFinite())
    return core::Error{"robot target has a NaN or infinite value"};
  if (std::abs(q.norm() - 1.0) > kRapidQuaternionNormTolerance)
    return core::Error{"robot target orientation is not a unit quaternion"};
  if (!insideWorkspace(p, impl_->options.workspace))
    return core::Error{"robot target is outside the workspace box"};
  TargetSlot slot;
  slot.command.kind = RapidCommand::Kind::kPose;
  slot.command.position_mm = p;
  slot.command.orientation = q.normalized();
  {
    std::lock_guard lock(impl_->target_mutex);
    slot.generation = ++impl_->generation;
    impl_->target = slot;
  }
  impl_->wake();
  return {};
}

void RapidClient::requestHold() {
  TargetSlot slot;
  slot.command.kind = RapidCommand::Kind::kHold;
  {
    std::lock_guard lock(impl_->target_mutex);
    slot.generation = ++impl_->generation;
    impl_->target = slot;
  }
  impl_->wake();
}

RapidClientStats RapidClient::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

bool RapidClient::takeFeedback(core::Pose& T_base_tool) {
  return impl_->feedback.take(T_base_tool);
}

// The client thread's own state and its steps, in the order run() takes them: connect (with
// back-off), take the newest target, wait while there is nothing to send or the rate limit holds
// it, send it, wait for its one reply. Stopping sends a last hold.
struct RapidClient::Impl::Session {
  Impl& client;
  const RapidClientOptions& options = client.options;
  tcp::Socket sock;
  tcp::LineReader reader;
  int backoff_ms = options.backoff_min_ms;
  int refused_backoff_ms = options.backoff_min_ms;  // after a refusal; reset by an ack
  std::uint32_t seq = 0;
  TargetSlot newest;                  // newest target seen by this thread
  std::uint64_t sent_generation = 0;  // generation of the last target sent on this connection
  core::TimestampNs last_send_ns = 0;
  bool warned_no_pose = false;       // the first ack without a pose is a warning, the rest are not
  bool warned_pose_dropped = false;  // likewise the first unusable pose
  bool warned_duplicate = false;     // likewise the first duplicate

  explicit Session(Impl& c) : client(c) {}

  bool stopping() const { return client.stop.load(std::memory_order_relaxed); }
  void pushRecord(const CommandRecord& r) const {
    if (client.commands) client.commands->pushRecord(r);
  }
  void disconnect() {
    sock.close();
    client.updateStats([](RapidClientStats& s) { s.connected = false; });
  }

  // One connection attempt; after a failure, the back-off sleep. False when stopped during it.
  bool connect() {
    auto c = tcp::connect(options.address, options.port, options.connect_timeout_ms);
    if (!c) {
      // The first failure of a kind is a warning with the OS's reason; repeats are debug.
      bool first_of_kind = false;
      client.updateStats([&](RapidClientStats& s) {
        ++s.connect_failures;
        ++s.retries;
        first_of_kind = s.last_error != c.error().message;
        s.last_error = c.error().message;
      });
      if (first_of_kind) {
        spdlog::warn("robot link: {}; retrying every {}..{} ms", c.error().message,
                     options.backoff_min_ms, options.backoff_max_ms);
      } else {
        spdlog::debug("robot link: {}; retry in {} ms", c.error().message, backoff_ms);
      }
      if (!client.sleepInterruptible(backoff_ms)) return false;
      backoff_ms = std::min(backoff_ms * 2, options.backoff_max_ms);
      return true;
    }
    sock = std::move(*c);
    reader.reset();
    backoff_ms = options.backoff_min_ms;
    sent_generation = 0;  // resend the newest target on the new connection
    client.updateStats([](RapidClientStats& s) {
      ++s.connects;
      s.connected = true;
      s.retries = 0;
      s.last_error.clear();
    });
    spdlog::info("robot link: connected to {}:{}", options.address, options.port);
    return true;
  }

  // Copies the newest target; true if it should go out now. Else waits (watching the socket so
  // a closed link is noticed) until a new target or hold wakes it, or a paced target's period
  // is over.
  bool readyToSend() {
    {
      std::lock_guard lock(client.target_mutex);
      newest = client.target;
    }
    const bool have_new = newest.generation != 0 && newest.generation != sent_generation;
    // The send-rate limit paces targets only: a hold goes out at once, or a stop that follows a
    // target closely would wait up to a whole period.
    const core::TimestampNs next_send_ns =
        last_send_ns + options.min_send_period_ms * core::kNsPerMs;
    const core::TimestampNs now_ns = core::Clock::nowNs();
    const bool is_hold = newest.command.kind == RapidCommand::Kind::kHold;
    const bool rate_limited = !is_hold && now_ns < next_send_ns;
    if (have_new && !rate_limited) return true;
    if (is_hold && newest.generation != 0 && options.hold_refresh_ms > 0 &&
        now_ns - last_send_ns >= options.hold_refresh_ms * core::kNsPerMs)
      return true;  // the hold again, for its ack's pose
    const int wait_ms =
        rate_limited
            ? static_cast<int>((next_send_ns - now_ns + core::kNsPerMs - 1) / core::kNsPerMs)
            : 20;
    const auto ev = reader.next(sock, wait_ms, client.wake_fd);
    if (ev == tcp::LineReader::Event::kLine) {
      // Nothing is in flight: only a refusal of the session means anything here.
      const auto reply = decodeReply(reader.line());
      if (reply.ok() && reply.value.kind == RapidReply::Kind::kReject &&
          rapidRejectEndsSession(reply.value.reason))
        takeRefusal(reply.value.reason);
      return false;
    }
    if (ev == tcp::LineReader::Event::kClosed || ev == tcp::LineReader::Event::kError) {
      spdlog::warn("robot link: controller closed the connection");
      sock.close();
      client.updateStats([](RapidClientStats& s) {
        s.connected = false;
        s.last_error = "controller closed the connection";
      });
    }
    return false;
  }

  // Sends the newest target under the next seq; false (and disconnected) if the send failed.
  bool send(CommandRecord& record) {
    RapidCommand cmd = newest.command;
    seq = (seq + 1) % kRapidSeqModulo;
    cmd.seq = seq;
    RapidBuffer buf;
    const std::size_t len = encodeCommand(cmd, buf);
    record.seq_index = seq;
    record.send_ns = core::Clock::nowNs();
    last_send_ns = record.send_ns;
    if (auto st = tcp::sendAll(sock, std::string_view(buf.data(), len)); !st) {
      spdlog::warn("robot link: {}", st.error().message);
      disconnect();
      return false;
    }
    sent_generation = newest.generation;
    const bool is_hold = cmd.kind == RapidCommand::Kind::kHold;
    client.updateStats([&](RapidClientStats& s) {
      ++s.sent;
      if (is_hold) ++s.holds_sent;
    });
    return true;
  }

  // One message in flight: waits for its reply, skipping stale replies to older seqs. No reply
  // by the deadline, or a lost connection, disconnects (the controller holds on its own).
  void awaitReply(CommandRecord& record) {
    const core::TimestampNs deadline = record.send_ns + options.reply_timeout_ms * core::kNsPerMs;
    while (!stopping()) {
      // Wait in slices of at most 20 ms so that a stop request is seen promptly.
      const auto left_ms = static_cast<int>((deadline - core::Clock::nowNs()) / core::kNsPerMs);
      const auto ev = reader.next(sock, std::clamp(left_ms, 0, 20));
      if (ev == tcp::LineReader::Event::kTimeout && left_ms > 20) continue;
      if (ev != tcp::LineReader::Event::kLine) {
        if (ev == tcp::LineReader::Event::kTimeout) {
          spdlog::warn("robot link: no reply to seq {} within {} ms; holding and reconnecting", seq,
                       options.reply_timeout_ms);
          client.updateStats([](RapidClientStats& s) { ++s.reply_timeouts; });
        } else {
          spdlog::warn("robot link: connection lost while waiting for seq {}", seq);
        }
        record.robot_state_code = kNoReplyStateCode;
        pushRecord(record);
        disconnect();
        return;
      }
      if (takeReply(record)) return;
    }
  }

  // The line just read: true if it answered the message in flight (and is recorded).
  bool takeReply(CommandRecord& record) {
    const auto reply = decodeReply(reader.line());
    if (!reply.ok()) {
      spdlog::warn("robot link: bad reply ({})", toError(reply.error).message);
      return false;
    }
    // A reject of a damaged message may not be able to name its seq; with one message in
    // flight it can only be about that one.
    const bool damaged = reply.value.kind == RapidReply::Kind::kReject &&
                         rapidRejectMeansDamaged(reply.value.reason);
    const bool refused =
        reply.value.kind == RapidReply::Kind::kReject && rapidRejectEndsSession(reply.value.reason);
    // A refusal names seq 0: it answers the connection, whatever was in flight.
    if (reply.value.seq != seq && !damaged && !refused) return false;  // an older command's
    record.reply_ns = core::Clock::nowNs();
    record.round_trip_ms = core::nsToMs(record.reply_ns - record.send_ns);
    if (reply.value.kind == RapidReply::Kind::kAck) {
      takeAck(reply.value, record);
    } else if (refused) {
      record.robot_state_code = -static_cast<int>(reply.value.reason);
      pushRecord(record);
      takeRefusal(reply.value.reason);
      return true;
    } else {
      takeReject(reply.value, damaged, record);
    }
    pushRecord(record);
    return true;
  }

  // The controller refused this connection (another session controls the arm, or this address
  // is not the one it serves) and closes it: say so, then try again after a back-off that grows
  // until a connection is acked, so a busy controller is not hammered.
  void takeRefusal(RapidReject why) {
    const std::string message =
        why == RapidReject::kBusy
            ? "controller refused the session: another client controls the arm (busy)"
            : "controller refused the session: this address is not its allowed client";
    bool first_of_kind = false;
    client.updateStats([&](RapidClientStats& s) {
      ++s.refused;
      ++s.retries;
      first_of_kind = s.last_error != message;
      s.last_error = message;
    });
    if (first_of_kind) {
      spdlog::error("robot link: {}; retrying every {}..{} ms", message, options.backoff_min_ms,
                    options.backoff_max_ms);
    } else {
      spdlog::debug("robot link: {}; retry in {} ms", message, refused_backoff_ms);
    }
    sock.close();
    client.updateStats([](RapidClientStats& s) { s.connected = false; });
    client.sleepInterruptible(refused_backoff_ms);
    refused_backoff_ms = std::min(refused_backoff_ms * 2, options.backoff_max_ms);
  }

  // The wire's checks passed; the arm must also be able to be there. A rounding's worth of
  // slack: the wire keeps 0.1 mm.
  static RapidDecodeError poseDropReason(const RapidReply& ack) {
    if (ack.pose_error.rejected()) return ack.pose_error;
    if (ack.has_pose && !irb140WithinReach(ack.position_mm, 1.0))
      return {RapidReject::kOutOfRange, "measured pose beyond the IRB140's reach"};
    return {};
  }

  // An ack answers the command in flight whatever its pose: seq and state are what safety
  // needs, the pose only feeds reprojection, so an unusable one is left out and counted.
  void takeAck(const RapidReply& ack, CommandRecord& record) {
    record.robot_state_code = ack.state_code;
    refused_backoff_ms = options.backoff_min_ms;
    const RapidDecodeError drop = poseDropReason(ack);
    const bool has_pose = ack.has_pose && !drop.rejected();
    if (has_pose) {
      client.feedback.publish(core::Pose{ack.position_mm, ack.orientation, record.reply_ns});
    } else if (drop.rejected()) {
      if (!warned_pose_dropped) {
        warned_pose_dropped = true;
        spdlog::warn(
            "robot link: an ack's pose was left out ({}); the ack is taken, the pose "
            "is not used for reprojection",
            toError(drop).message);
      }
    } else if (!warned_no_pose) {
      warned_no_pose = true;
      spdlog::warn(
          "robot link: the controller's acks carry no pose (an older TCPconnection.mod), so "
          "there is no camera pose at capture for reprojection; load the current "
          "rapid/TCPconnection.mod");
    }
    client.updateStats([&](RapidClientStats& s) {
      ++s.acked;
      if (has_pose) ++s.acked_with_pose;
      if (drop.rejected()) {
        ++s.ack_poses_dropped;
        s.last_pose_drop = drop.reason;
        s.last_pose_drop_detail = drop.detail;
      }
      s.last_state_code = ack.state_code;
      s.last_acked_seq = seq;
    });
  }

  void takeReject(const RapidReply& reject, bool damaged, CommandRecord& record) {
    record.robot_state_code = -static_cast<int>(reject.reason);
    spdlog::warn("robot link: controller rejected seq {}: {}", seq,
                 rejectReasonToken(reject.reason));
    client.updateStats([&](RapidClientStats& s) {
      ++s.rejected;
      s.last_reject = reject.reason;
    });
    // Damaged on the way (framing, checksum): send the newest target again at once rather
    // than wait for a timeout. A target the controller refused on its merits is not resent.
    // A duplicate was not applied: the newest target goes again, under the next seq.
    const bool duplicate = reject.reason == RapidReject::kDuplicate;
    if (duplicate) {
      client.updateStats([](RapidClientStats& s) { ++s.duplicates; });
      if (!warned_duplicate)
        spdlog::error(
            "robot link: the controller answered seq {} as a duplicate (it applied a newer "
            "seq in this session) and did not apply it; sending the newest target again",
            seq);
      warned_duplicate = true;
    }
    if (damaged || duplicate) {
      sent_generation = 0;
      client.updateStats([](RapidClientStats& s) { ++s.resent; });
    }
  }

  // On stop: a last hold, so the controller does not finish the move it was given.
  void sendFinalHold() {
    if (!sock.valid()) return;
    RapidCommand hold;
    hold.kind = RapidCommand::Kind::kHold;
    hold.seq = (seq + 1) % kRapidSeqModulo;
    RapidBuffer buf;
    const std::size_t len = encodeCommand(hold, buf);
    (void)tcp::sendAll(sock, std::string_view(buf.data(), len));
  }
};

void RapidClient::Impl::run() {
  pthread_setname_np(pthread_self(), "rapid-client");
  // A hold requested on a busy machine must not wait behind whole scheduler slices.
  if (const auto why = core::requestRealtimePriority(options.realtime_priority); !why.empty()) {
    spdlog::warn(
        "robot link: no real-time priority for the RAPID client thread ({}); running at normal "
        "priority (give the process CAP_SYS_NICE or an rtprio limit, or set "
        "robot.rapid_realtime_priority = 0)",
        why);
  }
  Session session(*this);
  while (!session.stopping()) {
    if (!session.sock.valid()) {
      if (!session.connect()) break;
      if (!session.sock.valid()) continue;  // failed: backed off, try again
    }
    if (!session.readyToSend()) continue;
    CommandRecord record;
    if (!session.send(record)) continue;
    session.awaitReply(record);
  }
  session.sendFinalHold();
}

}  // namespace periscope::robotlink
