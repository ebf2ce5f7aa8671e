// teleop/src/enable_config.cpp — keys, ranges and docs of [safety]'s enable and video-stall keys.
#include "teleop/enable_config.h"

namespace periscope::teleop {

void bindEnableConfig(core::ConfigBinder& b, EnableConfig& c) {
  b.choice(
      "enable", c.enable, kEnableChoiceNames,
      "How the arm is engaged: hold-to-run (it follows only while an enable input is held: "
      "the E key or a joystick button, safety.enable_joystick_*; release holds at once), toggle (E "
      "engages and disengages; only with robot.mode = sim), or auto (hold-to-run with rapid "
      "and egm, toggle with sim). A second layer: the cell's enabling device, FlexPendant "
      "and safety controller remain the safety functions (docs/safety.md)");
  b.value("hold_on_video_stall_ms", c.hold_on_video_stall_ms, {50.0, 10000.0},
          "Hold and disengage the arm when the newest camera frame on the display is older than "
          "this (stalled stream, camera gone, file ended, headset not showing the view); the "
          "operator re-engages, milliseconds");
  b.value("enable_joystick_device", c.enable_joystick_device,
          "Joystick whose button is a hold-to-run enable (/dev/input/jsN); empty: none");
  b.value("enable_joystick_button", c.enable_joystick_button, {0, 255},
          "Button number of the joystick enable (held: the arm may follow)");
}

EnableMode resolveEnableMode(EnableChoice choice, bool virtual_controller) {
  switch (choice) {
    case EnableChoice::kHoldToRun:
      return EnableMode::kHoldToRun;
    case EnableChoice::kToggle:
      return EnableMode::kToggle;
    case EnableChoice::kAuto:
      break;
  }
  return virtual_controller ? EnableMode::kToggle : EnableMode::kHoldToRun;
}

std::string enableChoiceProblem(EnableChoice choice, bool virtual_controller,
                                const std::string& robot_mode) {
  if (choice != EnableChoice::kToggle || virtual_controller) return "";
  return "\"toggle\" is refused with robot.mode = \"" + robot_mode +
         "\": a real arm follows only while an enable input is held (\"hold-to-run\", the "
         "default); toggle is for the virtual controller (robot.mode = \"sim\")";
}

}  // namespace periscope::teleop
