// teleop/operator_command.h — what the operator can ask of the loop (keys, or tests).
#pragma once

#include <cstdint>

namespace periscope::teleop {

enum class OperatorCommand : std::uint8_t {
  kToggleEngage,
  kEngage,
  kDisengage,
  kEmergencyStop,  // stops streaming and commands hold at once; latched until released
  kReleaseStop,
  kRecentre,   // the current head pose maps to the home camera pose
  kHorizonUp,  // prediction horizon +10 ms
  kHorizonDown,
};

}  // namespace periscope::teleop
