// app/src/run/input_wiring.h — the run's operator inputs wired to its loops: the keys the render
// loop acts on become commands of the robot loop (through LoopControl), and [run]'s stop inputs
// (run.estop_*) start teleop's teleop::EstopInputs (teleop/operator_input.h) on the robot loop.
//
// Keys: the Surface (renderer/surface.h) queues every press, so a press and release inside one
// frame still counts (polling the key state would miss it), whatever the frame rate; the
// render loop hands each frame's presses to applyOperatorKeys(). The HUD reads its own keys
// (H, lens tuning, S; renderer/hud.h); Escape closes the window (renderer/surface.h).
// Threads: applyOperatorKeys on the render thread only.
#pragma once

#include <memory>
#include <span>

#include "core/result.h"
#include "renderer/surface.h"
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

// The run's stop inputs from [run] (run.estop_*), calling teleop::RobotLoop::emergencyStop; with
// the default socket path busy, a warning and the other inputs only. `x11_window`: the surface's
// (0: none).
core::Result<std::unique_ptr<teleop::EstopInputs>> startStopInputs(const RunConfig& run,
                                                                   unsigned long x11_window,
                                                                   teleop::RobotLoop& robot_loop);

}  // namespace periscope::app::run
