// robotlink/src/robot_links.cpp — sim (virtual controller + client), rapid and egm links.
#include <fmt/format.h>
#include <netdb.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <limits>

#include "robotlink/egm_sensor_server.h"
#include "robotlink/rapid_client.h"
#include "robotlink/robot_link.h"
#include "robotlink/src/socket_address.h"
#include "robotlink/virtual_controller.h"

namespace periscope::robotlink {
namespace {

std::string rapidStatus(const RapidClientStats& s) {
  std::string state =
      s.connected ? "connected"
                  : fmt::format("DISCONNECTED (robot holds; {}; retry {})",
                                s.last_error.empty() ? "connecting" : s.last_error, s.retries);
  std::string line = fmt::format(
      "{} sent {} acked {} rejected {} resent {} timeouts {} reconnects {}", state, s.sent, s.acked,
      s.rejected, s.resent, s.reply_timeouts, s.connects > 0 ? s.connects - 1 : 0);
  // Acks without the pose: the controller runs an older TCPconnection.mod (no reprojection).
  const std::uint64_t without_pose = s.acked - s.acked_with_pose - s.ack_poses_dropped;
  if (s.acked > 0 && without_pose > 0)
    line += fmt::format(" (acks without pose {}: older controller module)", without_pose);
  if (s.ack_poses_dropped > 0)
    line += fmt::format(" (ack poses dropped {}, last: {}: {})", s.ack_poses_dropped,
                        rejectReasonToken(s.last_pose_drop), s.last_pose_drop_detail);
  return line;
}

std::string egmStatus(const EgmServerStats& s) {
  std::string line = fmt::format(
      "egm received {} replied {} echoed {} held {} missed {} reordered {} superseded {} "
      "rejected {} foreign {} sessions {}",
      s.received, s.replied, s.echoed, s.holds, s.missed, s.reordered, s.superseded, s.rejected,
      s.foreign, s.sessions);
  if (s.received == 0) line = "WAITING for the robot's first message | " + line;
  if (s.rejected > 0)
    line += fmt::format(" (last: {}: {})", egmRejectText(s.last_reject), s.last_reject_detail);
  if (!s.foreign_last_address.empty())
    line += fmt::format(" (last foreign: {})", s.foreign_last_address);
  return line;
}

class RapidLink final : public RobotLink {
 public:
  RapidLink(std::unique_ptr<RapidClient> client, std::unique_ptr<VirtualController> sim)
      : sim_(std::move(sim)), client_(std::move(client)) {}
  ~RapidLink() override { client_->requestHold(); }
  core::Status sendTarget(const core::Pose& T_base_flange) override {
    return client_->setTarget(T_base_flange);
  }
  void hold() override { client_->requestHold(); }
  bool pollFeedback(core::Pose& flange, std::array<double, 6>& joints) override {
    if (!sim_) {
      // A controller's ack carries its measured flange pose but no joints: NaN says unknown.
      if (!client_->takeFeedback(flange)) return false;
      joints.fill(std::numeric_limits<double>::quiet_NaN());
      return true;
    }
    // The embedded controller's arm is read directly: every motion tick, with its joints.
    const VirtualControllerState st = sim_->state();
    if (st.tcp.time_ns <= last_ns_) return false;
    last_ns_ = st.tcp.time_ns;
    flange = st.tcp;
    joints = st.joints_rad;
    return true;
  }
  // Acks carry the measured pose, unless the controller runs an older TCPconnection.mod: known
  // once acks arrived and none carried one.
  bool hasFeedback() const override {
    if (sim_) return true;
    const RapidClientStats s = client_->stats();
    return s.acked == 0 || s.acked_with_pose > 0;
  }
  std::string statusLine() const override {
    std::string s = (sim_ ? "sim/rapid " : "rapid ") + rapidStatus(client_->stats());
    if (sim_) {
      const auto st = sim_->state();
      // With no move completed there is no mean to show (not a 0 ms one).
      s += st.moves_completed > 0
               ? fmt::format(" | moves {} replaced {} mean {:.0f} ms", st.moves_completed,
                             st.moves_replaced, st.move_mean_ms)
               : fmt::format(" | moves 0 replaced {} mean —", st.moves_replaced);
    }
    return s;
  }

 private:
  // Declared first so it is destroyed last: the client says hold before the server goes.
  std::unique_ptr<VirtualController> sim_;
  std::unique_ptr<RapidClient> client_;
  core::TimestampNs last_ns_ = 0;  // feedback thread
};

// EGM holds inside the server (it answers the robot's own pose, latched), so the link keeps
// no target state of its own: every thread goes straight to the one owner.
class EgmLink final : public RobotLink {
 public:
  EgmLink(std::unique_ptr<EgmSensorServer> server, std::unique_ptr<VirtualController> sim)
      : server_(std::move(server)), sim_(std::move(sim)) {}
  ~EgmLink() override { server_->requestHold(); }
  core::Status sendTarget(const core::Pose& T_base_flange) override {
    return server_->setTarget(T_base_flange);
  }
  void hold() override { server_->requestHold(); }
  bool pollFeedback(core::Pose& flange, std::array<double, 6>& joints) override {
    EgmFeedback fb;
    if (!server_->takeFeedback(fb) || !fb.has_pose) return false;
    flange = fb.pose;
    flange.time_ns = fb.receive_ns;
    if (fb.has_joints) joints = fb.joints_rad;
    return true;
  }
  bool hasFeedback() const override { return true; }
  std::string statusLine() const override {
    return (sim_ ? "sim/" : "") + egmStatus(server_->stats());
  }

 private:
  std::unique_ptr<EgmSensorServer> server_;
  std::unique_ptr<VirtualController> sim_;  // sends to server_: destroyed first
};

bool looksNumeric(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(),
                                   [](unsigned char c) { return std::isdigit(c) || c == '.'; });
}

}  // namespace

core::Result<std::string> resolveRobotAddress(const RobotConfig& config) {
  const std::string& a = config.address;
  const std::string named = "robot.address = '" + a + "'";
  if (a.empty()) return core::Error{named + " is empty: give the controller's address"};
  // A literal, IPv4 or IPv6 (with a %scope for a link-local one), is used as it stands.
  if (net::SocketAddress::numeric(a, 0)) return a;
  // A dotted number that is not an IPv4 address (999.1.1.1) is a typo, not a host name; so is
  // something with a ':' that is not an IPv6 address.
  if (looksNumeric(a)) return core::Error{named + " is not a valid IPv4 address"};
  if (a.find(':') != std::string::npos) return core::Error{named + " is not a valid IPv6 address"};
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;  // the resolver's order (RFC 6724, gai.conf) picks v4 or v6
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(a.c_str(), nullptr, &hints, &found);
  if (rc != 0 || !found) {
    return core::Error{named + " is neither an IPv4/IPv6 address nor a resolvable host name (" +
                       gai_strerror(rc) + ")"};
  }
  char text[NI_MAXHOST] = "";
  const int ni = ::getnameinfo(found->ai_addr, found->ai_addrlen, text, sizeof(text), nullptr, 0,
                               NI_NUMERICHOST);
  ::freeaddrinfo(found);
  if (ni != 0)
    return core::Error{named + ": its address cannot be printed (" + gai_strerror(ni) + ")"};
  return std::string(text);
}

core::Result<std::unique_ptr<RobotLink>> openRobotLink(const RobotConfig& config,
                                                       core::TelemetryStream* commands) {
  if (config.mode == RobotMode::kSim && config.sim.protocol == SimProtocol::kEgm) {
    EgmServerOptions so = egmServerOptions(config);
    so.address = "127.0.0.1";
    so.port = 0;  // a free port; the embedded controller is told which
    auto server = EgmSensorServer::start(so, nullptr);
    if (!server) return server.error();
    VirtualControllerOptions vo = virtualControllerOptions(config);
    vo.protocol = VirtualControllerOptions::Protocol::kEgm;
    vo.bind_address = "127.0.0.1";
    vo.rapid_port = 0;
    vo.egm_sensor_address = "127.0.0.1";
    vo.egm_sensor_port = (*server)->port();
    auto sim = VirtualController::start(vo);
    if (!sim) return sim.error();
    return std::unique_ptr<RobotLink>(
        std::make_unique<EgmLink>(std::move(*server), std::move(*sim)));
  }
  if (config.mode == RobotMode::kSim) {
    VirtualControllerOptions vo = virtualControllerOptions(config);
    vo.protocol = VirtualControllerOptions::Protocol::kRapid;
    vo.bind_address = "127.0.0.1";
    vo.rapid_port = 0;
    auto sim = VirtualController::start(vo);
    if (!sim) return sim.error();
    RapidClientOptions co = rapidClientOptions(config);
    co.address = "127.0.0.1";
    co.port = (*sim)->rapidPort();
    auto client = RapidClient::start(co, commands);
    if (!client) return client.error();
    return std::unique_ptr<RobotLink>(
        std::make_unique<RapidLink>(std::move(*client), std::move(*sim)));
  }
  auto address = resolveRobotAddress(config);
  if (!address) return address.error();
  if (config.mode == RobotMode::kRapid) {
    RapidClientOptions co = rapidClientOptions(config);
    co.address = *address;
    auto client = RapidClient::start(co, commands);
    if (!client) return client.error();
    return std::unique_ptr<RobotLink>(std::make_unique<RapidLink>(std::move(*client), nullptr));
  }
  EgmServerOptions so = egmServerOptions(config);
  so.address = *address;
  auto server = EgmSensorServer::start(so, nullptr);
  if (!server)
    return core::Error{server.error().message + " (robot.address = '" + config.address +
                       "', robot.egm_port)"};
  return std::unique_ptr<RobotLink>(std::make_unique<EgmLink>(std::move(*server), nullptr));
}

}  // namespace periscope::robotlink
