// robotlink/virtual_controller/movel_model.cpp — the MoveL timing model of the virtual controller.
#include "robotlink/movel_model.h"

#include <algorithm>
#include <array>
#include <charconv>

namespace periscope::robotlink {

double moveLDurationMs(const MoveLModel& m, const core::Pose& from, const core::Pose& to) {
  const double dist_mm = (to.position_mm - from.position_mm).norm();
  const double angle_deg =
      core::radToDeg(core::angularDistanceRad(from.orientation, to.orientation));
  const double settle_ms = m.zone_mm > 0.0 ? 0.0 : m.fixed_ms;  // a fly-by point never stops
  const double ms =
      settle_ms + 1000.0 * dist_mm / m.speed_mm_per_s + 1000.0 * angle_deg / m.speed_deg_per_s;
  return std::clamp(ms, m.min_ms, m.max_ms);
}

double moveLProgress(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

std::optional<double> zoneRadiusMm(std::string_view zone) {
  if (zone == "fine") return 0.0;
  if (zone == "z0") return 0.3;
  if (zone.size() < 2 || zone.front() != 'z') return std::nullopt;
  int n = 0;
  const auto digits = zone.substr(1);
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (ec != std::errc{} || end != digits.data() + digits.size()) return std::nullopt;
  constexpr std::array<int, 13> kPredefined{1, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200};
  if (std::find(kPredefined.begin(), kPredefined.end(), n) == kPredefined.end())
    return std::nullopt;
  return static_cast<double>(n);
}

bool moveLMayStartNext(const MoveLModel& m, bool move_done, double since_start_ms,
                       const core::Pose& from, const core::Pose& to, const core::Pose& tcp) {
  if (m.zone_mm <= 0.0) return move_done;
  if (since_start_ms < m.fly_by_wait_ms) return false;
  if (move_done) return true;
  const double zone_mm = std::min(m.zone_mm, 0.5 * (to.position_mm - from.position_mm).norm());
  return (to.position_mm - tcp.position_mm).norm() <= zone_mm;
}

}  // namespace periscope::robotlink
