// app/src/run/input_wiring.cpp — the operator's keys to robot loop commands; [run]'s stop inputs.
#include "app/src/run/input_wiring.h"

#include <spdlog/spdlog.h>

#include "app/src/run/render_loop_parts.h"
#include "app/src/run_config.h"
#include "teleop/robot_loop.h"

namespace periscope::app::run {

void applyOperatorKeys(std::span<const renderer::Key> keys, LoopControl& control,
                       bool space_watched) {
  using renderer::Key;
  for (const Key key : keys) {
    switch (key) {
      case Key::kSpace:
        // Normally already done by the stop-input thread the moment X delivered the key.
        if (!space_watched) control.command(teleop::OperatorCommand::kEmergencyStop);
        break;
      case Key::kE:
        control.command(teleop::OperatorCommand::kToggleEngage);
        break;
      case Key::kX:
        control.command(teleop::OperatorCommand::kReleaseStop);
        break;
      case Key::kR:
        control.command(teleop::OperatorCommand::kRecentre);
        break;
      case Key::kUp:
        control.command(teleop::OperatorCommand::kHorizonUp);
        break;
      case Key::kDown:
        control.command(teleop::OperatorCommand::kHorizonDown);
        break;
      case Key::kP:
        control.reprojection_ = !control.reprojection_;
        break;
      case Key::kQ:
        control.quit_ = true;
        break;
      default:
        break;
    }
  }
}

core::Result<std::unique_ptr<teleop::EstopInputs>> startStopInputs(const RunConfig& rc,
                                                                   unsigned long x11_window,
                                                                   teleop::RobotLoop& robot_loop) {
  teleop::EstopInputOptions eo;
  eo.x11_window = x11_window;
  eo.joystick_device = rc.estop_joystick_device;
  eo.joystick_button = rc.estop_joystick_button;
  eo.realtime_priority = rc.estop_realtime_priority;
  const bool default_socket = rc.estop_socket.empty();
  if (rc.estop_socket != "off")
    eo.socket_path = default_socket ? teleop::defaultEstopSocketPath() : rc.estop_socket;
  const auto on_stop = [&robot_loop](core::TimestampNs event_ns, teleop::EstopSource) {
    robot_loop.emergencyStop(event_ns);
  };
  auto inputs = teleop::EstopInputs::start(eo, on_stop);
  if (!inputs && default_socket && !eo.socket_path.empty()) {
    spdlog::warn("{}; `periscope estop` will not reach this run", inputs.error().message);
    eo.socket_path.clear();
    inputs = teleop::EstopInputs::start(eo, on_stop);
  }
  if (!inputs) return inputs.error();
  if (!eo.socket_path.empty())
    spdlog::info("e-stop: `periscope estop` sends to {}", eo.socket_path);
  return inputs;
}

}  // namespace periscope::app::run
