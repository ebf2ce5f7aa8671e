// analysis/tracking_metrics.h — Ψ (area between curves, eq. 6–7), RMS and maximum error.
//
// Inputs share one time base (interpolate first, interpolation.h). Spacing may be uneven: each
// trapezoid uses its own step h = t[i+1] − t[i]. Ψ per axis is in mm·s or deg·s; the total sums
// the six as the thesis did (mixed units: a relative figure for comparing settings).
//
// Angular errors are taken on the rotations, not on differences of Euler angles (which blow up
// near a singularity and overstate a turn made while looking up): the error rotation
// E = q_follower⁻¹ · q_reference, in the follower's own head axes, as a rotation vector; its
// length is the geodesic error angle and its components along the up, right and back axes are
// the yaw, pitch and roll errors (each at most the geodesic angle).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>
#include <vector>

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
  std::array<AxisError, kAxisCount> axis{};  // angle axes: Ψ between the curves, RMS/max of E
  AxisError rotation{};                      // the geodesic error angle, deg·s and deg
  double psi_total = 0.0;                    // eq. 7: Σ axis Ψ
  double duration_s = 0.0;
};

// Reference and follower must have the same time stamps (asserted). Every axis by differences
// of the curves; see applyRotationErrors for the angles.
TrackingMetrics trackingMetrics(const PoseTrace& reference, const PoseTrace& follower);

// E at each sample: component_deg[i] = {roll, pitch, yaw} errors, angle_deg[i] = |E|.
struct RotationErrors {
  std::vector<std::array<double, 3>> component_deg;
  std::vector<double> angle_deg;
};
// Pairs by index (same times; asserted same size).
RotationErrors rotationErrors(std::span<const Eigen::Quaterniond> reference,
                              std::span<const Eigen::Quaterniond> follower);

// Replaces the angle axes' RMS and max by those of E's components and fills `rotation` (Ψ, RMS
// and max of |E|) on `time_s`. Ψ per angle axis stays the area between the curves (eq. 6).
void applyRotationErrors(TrackingMetrics& metrics, std::span<const double> time_s,
                         const RotationErrors& errors);

}  // namespace periscope::analysis
