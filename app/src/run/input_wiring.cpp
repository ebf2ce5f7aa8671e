// app/src/run/input_wiring.cpp — [run]'s stop inputs.
#include "app/src/run/input_wiring.h"

#include <spdlog/spdlog.h>

#include <cstdlib>

#include "app/src/run_config.h"
#include "teleop/robot_loop.h"

namespace periscope::app::run {

core::Result<std::unique_ptr<teleop::EstopInputs>> startStopInputs(const RunConfig& rc,
                                                                   unsigned long x11_window,
                                                                   StopRelay& stops) {
  teleop::EstopInputOptions eo;
  eo.x11_window = x11_window;
  eo.joystick_device = rc.estop_joystick_device;
  eo.joystick_button = rc.estop_joystick_button;
  eo.realtime_priority = rc.estop_realtime_priority;
  return teleop::EstopInputs::start(
      eo, [&stops](core::TimestampNs event_ns, teleop::EstopSource) { stops.stop(event_ns); });
}

core::Result<std::unique_ptr<teleop::EstopSocket>> startEstopSocket(const RunConfig& rc,
                                                                    StopRelay& stops) {
  if (rc.estop_socket == "off") {
    spdlog::warn(
        "e-stop: no control socket (run.estop_socket = \"off\" / --no-estop-socket): "
        "`periscope estop` cannot reach this run; only the window key and the joystick stop it");
    return std::unique_ptr<teleop::EstopSocket>();
  }
  // Outside $XDG_RUNTIME_DIR the default path's directory is made and checked here.
  const bool default_path = rc.estop_socket.empty();
  const char* xdg = std::getenv("XDG_RUNTIME_DIR");
  const bool own_directory = default_path && !(xdg && *xdg);
  const std::string path = default_path ? teleop::defaultEstopSocketPath() : rc.estop_socket;
  auto socket =
      teleop::EstopSocket::start(path, own_directory, rc.estop_realtime_priority,
                                 [&stops](core::TimestampNs event_ns) { stops.stop(event_ns); });
  if (!socket) return socket.error();
  spdlog::info("e-stop: `periscope estop` sends to {}", path);
  return socket;
}

}  // namespace periscope::app::run
