// analysis/tracking_metrics.h — Ψ (area between curves, eq. 6–7), RMS and maximum error.
//
// Inputs share one time base (interpolate first, interpolation.h). Spacing may be uneven: each
// trapezoid uses its own step h = t[i+1] − t[i]. Ψ per axis is in mm·s or deg·s; the total sums
// the six as the thesis did (mixed units: a relative figure for comparing settings).
#pragma once

#include <array>
#include <span>

#include "analysis/trace.h"

namespace periscope::analysis {

// ∫|a − b| dt by the trapezoidal rule on |a − b| (eq. 6), over [t.front(), t.back()].
double areaBetweenCurves(std::span<const double> time_s, std::span<const double> a,
                         std::span<const double> b);

struct AxisError {
  double psi = 0.0;      // area between curves, unit·s
  double rms = 0.0;      // sqrt(mean((a − b)²)), unit
  double max_abs = 0.0;  // max |a − b|, unit
};

struct TrackingMetrics {
  std::array<AxisError, kAxisCount> axis{};
  double psi_total = 0.0;  // eq. 7: Σ axis Ψ
  double duration_s = 0.0;
};

// Reference and follower must have the same time stamps (asserted).
TrackingMetrics trackingMetrics(const PoseTrace& reference, const PoseTrace& follower);

}  // namespace periscope::analysis
