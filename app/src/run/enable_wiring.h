// app/src/run/enable_wiring.h — [safety]'s hold-to-run enable inputs (teleop/enable_input.h)
// started on the robot loop: the E key held in the window, a joystick button, an OpenXR
// controller's enable action. Nothing with safety.enable in toggle mode. Render thread (start
// and stop), the inputs' own thread after.
#pragma once

#include <functional>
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
// `read_controller`: the OpenXR display's enable, polled at 1 kHz on the inputs' thread (empty:
// none); it must stay callable until the returned inputs are destroyed. The start-up log line
// names every enable input there is, or warns that nothing can move the arm.
// Errors: the joystick device cannot be opened (it names safety.enable_joystick_device).
core::Result<std::unique_ptr<teleop::EnableInputs>> startEnableInputs(
    teleop::EnableMode mode, const teleop::EnableConfig& enable, const RunConfig& run,
    unsigned long x11_window, teleop::RobotLoop& robot_loop,
    std::function<teleop::ControllerReading()> read_controller = {});
// The enable inputs `inputs` reads, for the log and the summary: "the E key or joystick button
// 3 of /dev/input/js0 or an OpenXR controller's trigger or squeeze"; "" if none.
std::string enableInputsText(const teleop::EnableInputs& inputs,
                             const teleop::EnableConfig& enable);

}  // namespace periscope::app::run
