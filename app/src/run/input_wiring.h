// app/src/run/input_wiring.h — [run]'s stop inputs (run.estop_*) wired to the run: teleop's
// teleop::EstopInputs (teleop/operator_input.h) and the control socket (teleop/estop_socket.h),
// each stopping through the run's StopRelay (stop_relay.h). The keys of the display loop's
// window become robot loop commands in the loop itself (teleop/display_loop.cpp).
#pragma once

#include <memory>
#include <span>

#include "app/src/run/stop_relay.h"
#include "core/result.h"
#include "renderer/surface.h"
#include "teleop/estop_socket.h"
#include "teleop/operator_input.h"

namespace periscope::teleop {
class RobotLoop;
}

namespace periscope::app::run {

struct RunConfig;

// The run's window key and joystick stop inputs from [run] (run.estop_joystick_*), stopping
// through `stops`. `x11_window`: the surface's (0: none).
core::Result<std::unique_ptr<teleop::EstopInputs>> startStopInputs(const RunConfig& run,
                                                                   unsigned long x11_window,
                                                                   StopRelay& stops);
// The control socket `periscope estop` sends to (run.estop_socket; "off": none, with a warning,
// and a null pointer). Errors: the path cannot be had (teleop/estop_socket.h): the run must not
// start without it.
core::Result<std::unique_ptr<teleop::EstopSocket>> startEstopSocket(const RunConfig& run,
                                                                    StopRelay& stops);

}  // namespace periscope::app::run
