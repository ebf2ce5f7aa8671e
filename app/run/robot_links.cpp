// app/run/robot_links.cpp — sim (virtual controller + client), rapid and egm links.
#include "app/run/robot_links.h"

#include <fmt/format.h>

#include <atomic>

#include "robotlink/egm_sensor_server.h"
#include "robotlink/rapid_client.h"
#include "robotlink/virtual_controller.h"

namespace periscope::app::run {
namespace {

std::string rapidStatus(const robotlink::RapidClientStats& s) {
  return fmt::format("{} sent {} acked {} rejected {} timeouts {} reconnects {}",
                     s.connected ? "connected" : "DISCONNECTED (robot holds)", s.sent, s.acked,
                     s.rejected, s.reply_timeouts, s.connects > 0 ? s.connects - 1 : 0);
}

std::string egmStatus(const robotlink::EgmServerStats& s) {
  return fmt::format("egm received {} replied {} echoed {} missed {} reordered {} sessions {}",
                     s.received, s.replied, s.echoed, s.missed, s.reordered, s.sessions);
}

bool takeEgmFeedback(robotlink::EgmSensorServer& server, core::Pose& flange,
                     std::array<double, 6>& joints) {
  robotlink::EgmFeedback fb;
  if (!server.takeFeedback(fb) || !fb.has_pose) return false;
  flange = fb.pose;
  flange.time_ns = fb.receive_ns;
  if (fb.has_joints) joints = fb.joints_rad;
  return true;
}

class RapidLink final : public RobotLink {
 public:
  RapidLink(std::unique_ptr<robotlink::RapidClient> client,
            std::unique_ptr<robotlink::VirtualController> sim)
      : sim_(std::move(sim)), client_(std::move(client)) {}
  ~RapidLink() override { client_->requestHold(); }
  core::Status sendTarget(const core::Pose& T_base_flange) override {
    return client_->setTarget(T_base_flange);
  }
  void hold() override { client_->requestHold(); }
  bool pollFeedback(core::Pose& flange, std::array<double, 6>& joints) override {
    if (!sim_) return false;  // a real controller's RAPID socket reports no pose
    const robotlink::VirtualControllerState st = sim_->state();
    if (st.tcp.time_ns <= last_ns_) return false;
    last_ns_ = st.tcp.time_ns;
    flange = st.tcp;
    joints = st.joints_rad;
    return true;
  }
  bool hasFeedback() const override { return sim_ != nullptr; }
  std::string statusLine() const override {
    std::string s = (sim_ ? "sim/rapid " : "rapid ") + rapidStatus(client_->stats());
    if (sim_) {
      const auto st = sim_->state();
      s += fmt::format(" | moves {} replaced {} mean {:.0f} ms", st.moves_completed,
                       st.moves_replaced, st.move_mean_ms);
    }
    return s;
  }

 private:
  // Declared first so it is destroyed last: the client says hold before the server goes.
  std::unique_ptr<robotlink::VirtualController> sim_;
  std::unique_ptr<robotlink::RapidClient> client_;
  core::TimestampNs last_ns_ = 0;
};

class EgmLink final : public RobotLink {
 public:
  EgmLink(std::unique_ptr<robotlink::EgmSensorServer> server,
          std::unique_ptr<robotlink::VirtualController> sim)
      : server_(std::move(server)), sim_(std::move(sim)) {}
  core::Status sendTarget(const core::Pose& T_base_flange) override {
    holding_.store(false);
    return server_->setTarget(T_base_flange);
  }
  // EGM holds by echoing the robot's own feedback: stop refreshing the target and it goes
  // stale within egm_target_timeout_ms. Re-sending the current feedback pose holds at once.
  void hold() override {
    holding_.store(true);
    if (last_flange_.time_ns != 0) (void)server_->setTarget(last_flange_);
  }
  bool pollFeedback(core::Pose& flange, std::array<double, 6>& joints) override {
    if (!takeEgmFeedback(*server_, flange, joints)) return false;
    last_flange_ = flange;
    if (holding_.load()) (void)server_->setTarget(flange);
    return true;
  }
  bool hasFeedback() const override { return true; }
  std::string statusLine() const override {
    return (sim_ ? "sim/" : "") + egmStatus(server_->stats());
  }

 private:
  std::unique_ptr<robotlink::EgmSensorServer> server_;
  std::unique_ptr<robotlink::VirtualController> sim_;  // sends to server_: destroyed first
  std::atomic<bool> holding_{true};
  core::Pose last_flange_;  // feedback thread
};

}  // namespace

core::Result<std::unique_ptr<RobotLink>> openRobotLink(const robotlink::RobotConfig& config,
                                                       core::TelemetryStream* commands) {
  if (config.mode == "sim" && config.sim.protocol == "egm") {
    robotlink::EgmServerOptions so = robotlink::egmServerOptions(config);
    so.address = "127.0.0.1";
    so.port = 0;  // a free port; the embedded controller is told which
    auto server = robotlink::EgmSensorServer::start(so, nullptr);
    if (!server) return server.error();
    robotlink::VirtualControllerOptions vo = robotlink::virtualControllerOptions(config);
    vo.protocol = robotlink::VirtualControllerOptions::Protocol::kEgm;
    vo.bind_address = "127.0.0.1";
    vo.rapid_port = 0;
    vo.egm_sensor_address = "127.0.0.1";
    vo.egm_sensor_port = (*server)->port();
    auto sim = robotlink::VirtualController::start(vo);
    if (!sim) return sim.error();
    return std::unique_ptr<RobotLink>(
        std::make_unique<EgmLink>(std::move(*server), std::move(*sim)));
  }
  if (config.mode == "sim") {
    robotlink::VirtualControllerOptions vo = robotlink::virtualControllerOptions(config);
    vo.protocol = robotlink::VirtualControllerOptions::Protocol::kRapid;
    vo.bind_address = "127.0.0.1";
    vo.rapid_port = 0;
    auto sim = robotlink::VirtualController::start(vo);
    if (!sim) return sim.error();
    robotlink::RapidClientOptions co = robotlink::rapidClientOptions(config);
    co.address = "127.0.0.1";
    co.port = (*sim)->rapidPort();
    auto client = robotlink::RapidClient::start(co, commands);
    if (!client) return client.error();
    return std::unique_ptr<RobotLink>(
        std::make_unique<RapidLink>(std::move(*client), std::move(*sim)));
  }
  if (config.mode == "rapid") {
    auto client = robotlink::RapidClient::start(robotlink::rapidClientOptions(config), commands);
    if (!client) return client.error();
    return std::unique_ptr<RobotLink>(std::make_unique<RapidLink>(std::move(*client), nullptr));
  }
  if (config.mode == "egm") {
    auto server = robotlink::EgmSensorServer::start(robotlink::egmServerOptions(config), nullptr);
    if (!server) return server.error();
    return std::unique_ptr<RobotLink>(std::make_unique<EgmLink>(std::move(*server), nullptr));
  }
  return core::Error{"robot.mode = '" + config.mode + "': expected sim, rapid or egm"};
}

}  // namespace periscope::app::run
