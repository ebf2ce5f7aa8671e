// app/src/cmd_estop.cpp — `periscope estop`: stops the arm of a running `periscope run` from any
// terminal or script, without the window's focus: one datagram on the run's control socket, and
// success only once the run has answered that the hold is commanded.
#include <iostream>

#include "app/src/commands.h"
#include "teleop/estop_socket.h"

namespace periscope::app {

void addEstopCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "estop",
      "Emergency stop: the running `periscope run` commands the robot to hold at once and "
      "answers; exits 0 only on that answer (within 200 ms)");
  auto socket = std::make_shared<std::string>();
  // The config is never read here: a stop must not wait on (or fail with) a file that does
  // not parse. A run with its own run.estop_socket is reached with --socket.
  cmd->add_option("--socket", *socket,
                  "The run's control socket, when its run.estop_socket names one (default: " +
                      teleop::defaultEstopSocketPath() + ")");
  cmd->callback([&ctx, socket] {
    const std::string path = socket->empty() ? teleop::defaultEstopSocketPath() : *socket;
    auto ack = teleop::sendEstop(path);
    if (!ack) {
      std::cerr << "periscope estop: " << ack.error().message
                << "; the arm was NOT confirmed held: use the cell's emergency stop\n";
      ctx.exit_code = 1;
      return;
    }
    std::cout << "arm held at " << teleop::formatRealtimeNs(ack->held_realtime_ns) << " by run "
              << ack->pid << "\n";
  });
}

}  // namespace periscope::app
