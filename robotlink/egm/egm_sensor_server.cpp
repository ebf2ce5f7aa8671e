// robotlink/egm/egm_sensor_server.cpp — the EGM reply thread: receive, track seqno, answer.
#include "robotlink/egm_sensor_server.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <thread>

#include "core/latest_value.h"
#include "egm/udp_link.h"
#include "robotlink/egm_sequence.h"
#include "robotlink/robot_telemetry.h"

namespace periscope::robotlink {
namespace {

struct Counters {
  std::atomic<std::uint64_t> received{0}, replied{0}, echoed{0}, missed{0}, reordered{0},
      superseded{0}, rejected{0}, sessions{0};
  std::atomic<std::uint8_t> last_reject{0};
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
  core::LatestValue<core::Pose> target;
  core::LatestValue<EgmFeedback> feedback;
  Counters counters;
  std::atomic<bool> stop{false};
  std::thread thread;
  core::TimestampNs start_ns = core::Clock::nowNs();

  void run();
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
  impl->robot_state = robot_state;
  impl->socket = std::move(*sock);
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  spdlog::info("EGM sensor server listening on {}:{}", options.address, raw->socket.port());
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
  impl_->target.publish(t);
  return {};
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
  s.last_reject = static_cast<EgmReject>(c.last_reject.load());
  s.max_reply_ns = c.max_reply_ns.load();
  return s;
}

void EgmSensorServer::Impl::run() {
  EgmCodec codec;
  EgmSeqTracker tracker;
  std::array<std::uint8_t, kEgmMaxMessageBytes> in{};
  std::array<std::uint8_t, kEgmMaxMessageBytes> out{};
  core::Pose newest_target;
  bool have_target = false;
  std::uint32_t reply_seqno = 0;

  while (!stop.load(std::memory_order_relaxed)) {
    if (!socket.waitReadable(20)) continue;
    // Drain: keep only the newest valid robot message waiting in the socket.
    bool have_msg = false;
    EgmRobotMessage msg;
    sockaddr_in from{};
    core::TimestampNs receive_ns = 0;
    for (;;) {
      sockaddr_in src{};
      const long n = socket.receive(in, src);
      if (n < 0) break;
      const core::TimestampNs now = core::Clock::nowNs();
      bump(counters.received);
      auto decoded = n > static_cast<long>(in.size())
                         ? EgmDecoded<EgmRobotMessage>{{}, EgmReject::kTooLarge}
                         : codec.decodeRobot({in.data(), static_cast<std::size_t>(n)});
      if (!decoded.ok()) {
        bump(counters.rejected);
        counters.last_reject.store(static_cast<std::uint8_t>(decoded.error));
        continue;
      }
      std::uint32_t missed = 0;
      const auto verdict = tracker.observe(decoded.value.seqno, now, missed);
      if (verdict == EgmSeqVerdict::kStale) {
        bump(counters.reordered);
        continue;
      }
      if (verdict == EgmSeqVerdict::kNewSession) bump(counters.sessions);
      if (missed) bump(counters.missed, missed);
      if (have_msg) bump(counters.superseded);
      msg = decoded.value;
      from = src;
      receive_ns = now;
      have_msg = true;
    }
    if (!have_msg) continue;

    EgmFeedback fb;
    fb.receive_ns = receive_ns;
    fb.robot_time_ns = msg.robot_time_ns;
    fb.seqno = msg.seqno;
    fb.has_joints = msg.has_joints;
    fb.joints_rad = msg.feedback_joints_rad;
    fb.has_pose = msg.has_pose;
    fb.pose.position_mm = msg.feedback_position_mm;
    fb.pose.orientation = msg.feedback_orientation;
    fb.pose.time_ns = receive_ns;
    fb.rapid_state = msg.rapid_state;
    fb.mci_state = msg.mci_state;
    feedback.publish(fb);

    if (target.take(newest_target)) have_target = true;
    EgmSensorMessage reply;
    reply.seqno = ++reply_seqno;
    reply.tm_ms = static_cast<std::uint32_t>((receive_ns - start_ns) / core::kNsPerMs);
    const bool fresh = have_target && receive_ns - newest_target.time_ns <=
                                          options.target_timeout_ms * core::kNsPerMs;
    if (fresh) {
      reply.position_mm = newest_target.position_mm;
      reply.orientation = newest_target.orientation;
    } else if (msg.has_pose) {
      reply.position_mm = msg.feedback_position_mm;  // hold where the robot is
      reply.orientation = msg.feedback_orientation;
      bump(counters.echoed);
    } else {
      continue;  // joints only and no target: nothing safe to say; the robot times out and holds
    }
    const std::size_t len = codec.encodeSensor(reply, out);
    if (len > 0 && socket.send({out.data(), len}, from)) bump(counters.replied);
    const core::DurationNs took = core::Clock::nowNs() - receive_ns;
    if (took > counters.max_reply_ns.load(std::memory_order_relaxed))
      counters.max_reply_ns.store(took, std::memory_order_relaxed);

    if (robot_state && msg.has_pose) {
      RobotStateRecord r;
      r.time_ns = receive_ns;
      r.position_mm = {msg.feedback_position_mm.x(), msg.feedback_position_mm.y(),
                       msg.feedback_position_mm.z()};
      r.quaternion_wxyz = {msg.feedback_orientation.w(), msg.feedback_orientation.x(),
                           msg.feedback_orientation.y(), msg.feedback_orientation.z()};
      for (std::size_t i = 0; i < 6; ++i)
        r.joints_deg[i] = core::radToDeg(msg.feedback_joints_rad[i]);
      robot_state->pushRecord(r);
    }
  }
}

}  // namespace periscope::robotlink
