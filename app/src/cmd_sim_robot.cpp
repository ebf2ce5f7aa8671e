// app/src/cmd_sim_robot.cpp — `periscope sim-robot`: the virtual IRC5 + IRB140 as its own process.
//
// Plays the controller on loopback: the RAPID-socket server (robot.sim.protocol = "rapid",
// port robot.rapid_port) or the EGM robot side sending to robot.egm_port ("egm"). Runs until
// SIGINT/SIGTERM or --duration-s, logging its state once a second.
#include <spdlog/spdlog.h>

#include "app/src/commands.h"
#include "core/clock.h"
#include "core/stop_signal.h"
#include "robotlink/robotlink_config.h"
#include "robotlink/virtual_controller.h"

namespace periscope::app {

void addSimRobotCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "sim-robot", "Run the virtual IRC5 + IRB140 (RAPID-socket server or EGM robot side)");
  auto duration_s = std::make_shared<double>(0.0);
  cmd->add_option("--duration-s", *duration_s, "Stop after this long, seconds (0: until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  cmd->callback([&ctx, duration_s] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    const auto& robot = loaded->config.robot;
    auto options = robotlink::virtualControllerOptions(robot);
    auto sim = robotlink::VirtualController::start(options);
    if (!sim) {
      spdlog::error("sim-robot: {}", sim.error().message);
      ctx.exit_code = 1;
      return;
    }
    if (options.protocol == robotlink::VirtualControllerOptions::Protocol::kRapid)
      spdlog::info("sim-robot: RAPID-socket server on {}:{}", options.bind_address,
                   (*sim)->rapidPort());
    else
      spdlog::info("sim-robot: EGM robot side sending to {}:{} every {} ms",
                   options.egm_sensor_address, options.egm_sensor_port, options.tick_ms);
    const core::TimestampNs start = core::Clock::nowNs();
    core::TimestampNs next_report = start + core::kNsPerS;
    while (!core::stopRequested()) {
      const core::TimestampNs now = core::Clock::nowNs();
      if (*duration_s > 0 && now - start >= core::sToNs(*duration_s)) break;
      core::Clock::sleepUntilNs(std::min(now + 20 * core::kNsPerMs, next_report));
      if (core::Clock::nowNs() >= next_report) {
        next_report += core::kNsPerS;
        const auto s = (*sim)->state();
        const auto& p = s.tcp.position_mm;
        spdlog::info(
            "sim-robot: tcp ({:.1f}, {:.1f}, {:.1f}) mm, state {}, accepted {}, rejected {}, "
            "moves {} (MoveL {:.0f}/{:.0f}/{:.0f} ms), watchdog stops {}, egm sent {} replies {}",
            p.x(), p.y(), p.z(), s.state_code, s.commands_accepted, s.commands_rejected,
            s.moves_completed, s.move_min_ms, s.move_mean_ms, s.move_max_ms, s.watchdog_stops,
            s.egm_sent, s.egm_replies);
      }
    }
    spdlog::info("sim-robot: stopping");
  });
}

}  // namespace periscope::app
