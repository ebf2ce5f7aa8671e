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

RotationErrors rotationErrors(std::span<const Eigen::Quaterniond> reference,
                              std::span<const Eigen::Quaterniond> follower) {
  assert(reference.size() == follower.size() && "rotationErrors: pair the orientations first");
  RotationErrors out;
  out.component_deg.reserve(reference.size());
  out.angle_deg.reserve(reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    Eigen::Quaterniond e = follower[i].normalized().conjugate() * reference[i].normalized();
    if (e.w() < 0.0) e.coeffs() = -e.coeffs();  // the shorter way round
    const Eigen::Vector3d v = e.vec();
    const double sin_half = v.norm();
    const double angle = 2.0 * std::atan2(sin_half, e.w());
    const Eigen::Vector3d rotvec =
        sin_half > 1e-15 ? Eigen::Vector3d(v * (angle / sin_half)) : Eigen::Vector3d(2.0 * v);
    const Eigen::Vector3d deg = rotvec * (180.0 / core::kPi);
    // HMD axes: x right (pitch), y up (yaw), z back (roll).
    out.component_deg.push_back({deg.z(), deg.x(), deg.y()});
    out.angle_deg.push_back(core::radToDeg(angle));
  }
  return out;
}

void applyRotationErrors(TrackingMetrics& m, std::span<const double> time_s,
                         const RotationErrors& errors) {
  const std::size_t n = errors.angle_deg.size();
  assert(time_s.size() == n && "applyRotationErrors: one error per time");
  if (n == 0) return;
  const std::vector<double> zero(n, 0.0);
  for (std::size_t c = 0; c < 3; ++c) {
    AxisError& e = m.axis[3 + c];
    double sq = 0.0;
    e.max_abs = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = errors.component_deg[i][c];
      sq += d * d;
      e.max_abs = std::max(e.max_abs, std::abs(d));
    }
    e.rms = std::sqrt(sq / static_cast<double>(n));
  }
  AxisError& r = m.rotation;
  r.psi = areaBetweenCurves(time_s, errors.angle_deg, zero);
  double sq = 0.0;
  r.max_abs = 0.0;
  for (double d : errors.angle_deg) {
    sq += d * d;
    r.max_abs = std::max(r.max_abs, d);
  }
  r.rms = std::sqrt(sq / static_cast<double>(n));
}

}  // namespace periscope::analysis
