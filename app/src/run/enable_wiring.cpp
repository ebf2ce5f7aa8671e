// app/src/run/enable_wiring.cpp — the hold-to-run enable inputs wired to the robot loop.
#include "app/src/run/enable_wiring.h"

#include <spdlog/spdlog.h>

#include <string>

#include "app/src/run_config.h"
#include "teleop/robot_loop.h"

namespace periscope::app::run {

std::string enableInputsText(const teleop::EnableInputs& inputs,
                             const teleop::EnableConfig& enable) {
  std::string what = inputs.watchesWindowKey() ? "the E key" : "";
  const auto add = [&what](const std::string& input) {
    what += (what.empty() ? "" : " or ") + input;
  };
  if (!enable.enable_joystick_device.empty())
    add("joystick button " + std::to_string(enable.enable_joystick_button) + " of " +
        enable.enable_joystick_device);
  if (inputs.readsController()) add("an OpenXR controller's trigger or squeeze");
  return what;
}

core::Result<std::unique_ptr<teleop::EnableInputs>> startEnableInputs(
    teleop::EnableMode mode, const teleop::EnableConfig& enable, const RunConfig& run,
    unsigned long x11_window, teleop::RobotLoop& robot_loop,
    std::function<teleop::ControllerReading()> read_controller) {
  if (mode != teleop::EnableMode::kHoldToRun) return std::unique_ptr<teleop::EnableInputs>();
  teleop::EnableInputOptions o;
  o.x11_window = x11_window;
  o.joystick_device = enable.enable_joystick_device;
  o.joystick_button = enable.enable_joystick_button;
  // The release is as urgent as a stop: the same priority as the stop-input thread.
  o.realtime_priority = run.estop_realtime_priority;
  o.read_controller = std::move(read_controller);
  auto inputs = teleop::EnableInputs::start(
      o, [&robot_loop](teleop::EnableSource source, bool held, core::TimestampNs event_ns) {
        robot_loop.setEnable(source, held, event_ns);
      });
  if (!inputs) return inputs.error();
  const std::string what = enableInputsText(**inputs, enable);
  if (what.empty()) {
    spdlog::warn(
        "enable: hold-to-run (safety.enable) with no enable input here (no E key, no "
        "safety.enable_joystick_device, no OpenXR controller): nothing can move the arm");
  } else {
    spdlog::info("enable: hold-to-run (safety.enable): the arm follows only while {} is held",
                 what);
  }
  return inputs;
}

}  // namespace periscope::app::run
