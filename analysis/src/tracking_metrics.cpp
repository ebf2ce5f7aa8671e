// analysis/src/tracking_metrics.cpp — trapezoidal Ψ, RMS and max error per axis.
#include "analysis/tracking_metrics.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace periscope::analysis {

double areaBetweenCurves(std::span<const double> time_s, std::span<const double> a,
                         std::span<const double> b) {
  assert(time_s.size() == a.size() && a.size() == b.size() && "areaBetweenCurves: sizes differ");
  double area = 0.0;
  for (std::size_t i = 0; i + 1 < time_s.size(); ++i) {
    const double h = time_s[i + 1] - time_s[i];
    area += 0.5 * h * (std::abs(a[i + 1] - b[i + 1]) + std::abs(a[i] - b[i]));
  }
  return area;
}

TrackingMetrics trackingMetrics(const PoseTrace& reference, const PoseTrace& follower) {
  assert(reference.size() == follower.size() && "trackingMetrics: resample the follower first");
  TrackingMetrics m;
  const std::size_t n = reference.size();
  if (n == 0) return m;
  m.duration_s = reference.time_s.back() - reference.time_s.front();
  for (std::size_t a = 0; a < kAxisCount; ++a) {
    AxisError& e = m.axis[a];
    e.psi = areaBetweenCurves(reference.time_s, reference.axis[a], follower.axis[a]);
    double sq = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = reference.axis[a][i] - follower.axis[a][i];
      sq += d * d;
      e.max_abs = std::max(e.max_abs, std::abs(d));
    }
    e.rms = std::sqrt(sq / static_cast<double>(n));
    m.psi_total += e.psi;
  }
  return m;
}

}  // namespace periscope::analysis
