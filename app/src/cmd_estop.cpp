// app/src/cmd_estop.cpp — `periscope estop`: stops the arm of a running `periscope run` from any
// terminal or script, without the window's focus (one datagram on the run's control socket).
#include <spdlog/spdlog.h>

#include <iostream>

#include "app/src/commands.h"
#include "teleop/operator_input.h"

namespace periscope::app {

void addEstopCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "estop", "Emergency stop: the running `periscope run` commands the robot to hold at once");
  auto socket = std::make_shared<std::string>();
  cmd->add_option("--socket", *socket,
                  "The run's control socket (default: run.estop_socket, else " +
                      teleop::defaultEstopSocketPath() + ")");
  cmd->callback([&ctx, socket] {
    std::string path = *socket;
    if (path.empty()) {
      auto loaded = ctx.loadConfig();
      if (!loaded) return;
      path = loaded->config.run.estop_socket;
      if (path == "off") {
        std::cerr << "periscope estop: run.estop_socket = \"off\": the run has no control socket\n";
        ctx.exit_code = 2;
        return;
      }
      if (path.empty()) path = teleop::defaultEstopSocketPath();
    }
    if (auto st = teleop::sendEstop(path); !st) {
      std::cerr << "periscope estop: " << st.error().message << "\n";
      ctx.exit_code = 1;
      return;
    }
    std::cout << "emergency stop sent to " << path << "\n";
  });
}

}  // namespace periscope::app
