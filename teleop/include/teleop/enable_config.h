// teleop/enable_config.h — the operator-side safety keys of [safety]: the enable (hold-to-run or
// toggle) and the hold when the operator cannot see (video stall). The limiter's own keys are
// robotlink's (robotlink/robotlink_config.h); both bind into the same [safety] section.
//
// Values are range-checked once by the binder; the rule between these keys and robot.mode
// (toggle only with the virtual controller) is checked in app/'s validate().
#pragma once

#include <string>

#include "core/config.h"

namespace periscope::teleop {

// How the operator engages the arm (RobotLoop, teleop/robot_loop.h).
enum class EnableMode : std::uint8_t {
  kToggle,     // E engages, E again (or a stop) disengages
  kHoldToRun,  // the arm follows only while an enable input is held; release holds at once
};

enum class EnableChoice : std::uint8_t { kAuto, kHoldToRun, kToggle };
inline constexpr core::EnumNames<EnableChoice, 3> kEnableChoiceNames{
    {{"auto", EnableChoice::kAuto},
     {"hold-to-run", EnableChoice::kHoldToRun},
     {"toggle", EnableChoice::kToggle}}};

struct EnableConfig {
  // auto: hold-to-run with a real controller (robot.mode rapid or egm), toggle with the
  // virtual controller (robot.mode sim).
  EnableChoice enable = EnableChoice::kAuto;
  // The newest camera frame on the display older than this while engaged: the arm holds and
  // disengages (the operator re-engages).
  double hold_on_video_stall_ms = 250.0;
  std::string enable_joystick_device;  // "": no joystick enable (Linux joystick, /dev/input/jsN)
  int enable_joystick_button = 0;
};
void bindEnableConfig(core::ConfigBinder& b, EnableConfig& c);

// The mode in force: `virtual_controller` is robot.mode = sim.
EnableMode resolveEnableMode(EnableChoice choice, bool virtual_controller);
// The text of the error for safety.enable = "toggle" with a real controller, or "" if allowed.
std::string enableChoiceProblem(EnableChoice choice, bool virtual_controller,
                                const std::string& robot_mode);

}  // namespace periscope::teleop
