// robotlink/movel_model.h — how long the virtual controller's MoveL takes, and its path shape.
//
// The thesis measured MoveL (vmax, zone fine) on the IRC5 + IRB140 over 10 000 commands: 61 /
// 123 / 209 ms min / average / max (Table 3), longer for larger steps (Fig. 52). The model is a
// fixed settle time plus the time to cover the step at a Cartesian and an angular speed,
// clamped to the measured range:
//   duration = clamp(fixed_ms + |Δp| / speed_mm_per_ms + angle / speed_deg_per_ms, min, max)
// The defaults put the few-millimetre, few-degree steps of head tracking near the thesis's
// 123 ms average; the clamp reproduces the 61 and 209 ms bounds exactly. Pure functions.
//
// Zone (RAPID zonedata). fine (zone_mm = 0) is a stop point: the arm reaches the target and
// settles (fixed_ms) before the next MoveL starts. zN (zone_mm = N) is a fly-by point: the arm
// does not settle (no fixed_ms; the measured min/max bounds still apply), and a waiting target
// starts its move (a corner path from wherever the TCP is) as soon as the TCP is within the zone
// of the current target: within zone_mm, but never more than half the move's length (RAPID
// shrinks larger zones the same way). Only the TCP position zone is modelled; a move that is a
// pure reorientation ends as with fine, minus the settle. With fly-by points the thesis's move
// loop needed WaitTime 0.1 s between MoveLs ("Correct regain impossible" otherwise, §4.9.5),
// so a fly-by MoveL starts no sooner than fly_by_wait_ms after the previous one started.
#pragma once

#include <optional>
#include <string_view>

#include "core/pose.h"

namespace periscope::robotlink {

struct MoveLModel {
  double min_ms = 61.0;
  double max_ms = 209.0;
  double fixed_ms = 61.0;          // settle in zone fine, even for a zero-length move
  double speed_mm_per_s = 400.0;   // Cartesian part
  double speed_deg_per_s = 150.0;  // reorientation part
  double zone_mm = 0.0;            // 0: fine (stop point); > 0: fly-by zone radius (z10 = 10)
  double fly_by_wait_ms = 100.0;   // fly-by only: WaitTime between MoveLs (thesis §4.9.5)
};

// The TCP zone radius of a RAPID zonedata name: "fine" -> 0, "z0" -> 0.3, "zN" -> N for ABB's
// predefined N (1 5 10 15 20 30 40 50 60 80 100 150 200); nullopt for anything else.
std::optional<double> zoneRadiusMm(std::string_view zone);

double moveLDurationMs(const MoveLModel& m, const core::Pose& from, const core::Pose& to);

// Fraction of the path covered at fraction `t` of the move (0..1): a smooth start and stop
// (zone fine), 3t^2 - 2t^3.
double moveLProgress(double t);

// Whether the next waiting MoveL may start now. `move_done`: the current move reached its
// target (or there is none); `since_start_ms`: time since the current move started; `from` and
// `to`: the current move's start and target; `tcp`: where the TCP is now. fine: only when done;
// fly-by: after fly_by_wait_ms, once done or inside the zone (see above).
bool moveLMayStartNext(const MoveLModel& m, bool move_done, double since_start_ms,
                       const core::Pose& from, const core::Pose& to, const core::Pose& tcp);

}  // namespace periscope::robotlink
