// app/src/run/enable_wiring.h — [safety]'s hold-to-run enable inputs (teleop/enable_input.h)
// started on the robot loop: the E key held in the window, a joystick button. Nothing with
// safety.enable in toggle mode. Render thread (start and stop), the inputs' own thread after.
#pragma once

#include <memory>

#include "core/result.h"
#include "teleop/enable_config.h"
#include "teleop/enable_input.h"

namespace periscope::teleop {
class RobotLoop;
}

namespace periscope::app::run {

struct RunConfig;

// Null (no thread) when `mode` is toggle. `x11_window`: the surface's (0: none, no key).
// Errors: the joystick device cannot be opened (it names safety.enable_joystick_device).
core::Result<std::unique_ptr<teleop::EnableInputs>> startEnableInputs(
    teleop::EnableMode mode, const teleop::EnableConfig& enable, const RunConfig& run,
    unsigned long x11_window, teleop::RobotLoop& robot_loop);

}  // namespace periscope::app::run
