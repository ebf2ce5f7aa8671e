// robotlink/sim/movel_model.cpp — the MoveL timing model of the virtual controller.
#include "robotlink/movel_model.h"

#include <algorithm>

namespace periscope::robotlink {

double moveLDurationMs(const MoveLModel& m, const core::Pose& from, const core::Pose& to) {
  const double dist_mm = (to.position_mm - from.position_mm).norm();
  const double angle_deg =
      core::radToDeg(core::angularDistanceRad(from.orientation, to.orientation));
  const double ms =
      m.fixed_ms + 1000.0 * dist_mm / m.speed_mm_per_s + 1000.0 * angle_deg / m.speed_deg_per_s;
  return std::clamp(ms, m.min_ms, m.max_ms);
}

double moveLProgress(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace periscope::robotlink
