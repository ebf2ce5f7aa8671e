// robotlink/movel_model.h — how long the virtual controller's MoveL takes, and its path shape.
//
// The thesis measured MoveL (vmax, zone fine) on the IRC5 + IRB140 over 10 000 commands: 61 /
// 123 / 209 ms min / average / max (Table 3), longer for larger steps (Fig. 52). The model is a
// fixed settle time plus the time to cover the step at a Cartesian and an angular speed,
// clamped to the measured range:
//   duration = clamp(fixed_ms + |Δp| / speed_mm_per_ms + angle / speed_deg_per_ms, min, max)
// The defaults put the few-millimetre, few-degree steps of head tracking near the thesis's
// 123 ms average; the clamp reproduces the 61 and 209 ms bounds exactly. Pure functions.
#pragma once

#include "core/pose.h"

namespace periscope::robotlink {

struct MoveLModel {
  double min_ms = 61.0;
  double max_ms = 209.0;
  double fixed_ms = 61.0;          // settle in zone fine, even for a zero-length move
  double speed_mm_per_s = 400.0;   // Cartesian part
  double speed_deg_per_s = 150.0;  // reorientation part
};

double moveLDurationMs(const MoveLModel& m, const core::Pose& from, const core::Pose& to);

// Fraction of the path covered at fraction `t` of the move (0..1): a smooth start and stop
// (zone fine), 3t^2 - 2t^3.
double moveLProgress(double t);

}  // namespace periscope::robotlink
