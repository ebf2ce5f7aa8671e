// app/src/run/input_wiring.h — the run's operator inputs wired to its loops: the keys the render
// loop acts on become commands of the robot loop (through LoopControl), and [run]'s stop inputs
// (run.estop_*) start teleop's teleop::EstopInputs (teleop/operator_input.h) and the control
// socket (teleop/estop_socket.h), each stopping through the run's StopRelay (stop_relay.h).
//
// Keys: the Surface (renderer/surface.h) queues every press, so a press and release inside one
// frame still counts (polling the key state would miss it), whatever the frame rate; the
// render loop hands each frame's presses to applyOperatorKeys(). The HUD reads its own keys
// (H, lens tuning, S; renderer/hud.h); Escape closes the window (renderer/surface.h).
// Threads: applyOperatorKeys on the render thread only.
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

class LoopControl;
struct RunConfig;

// The render loop's keys, oldest first: Space emergency stop (only when `space_watched` is
// false: the stop-input thread has already acted on it), E engage/disengage, X release the
// stop, R recentre, Up/Down prediction horizon, P reprojection on/off, Q quit.
void applyOperatorKeys(std::span<const renderer::Key> keys, LoopControl& control,
                       bool space_watched);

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
