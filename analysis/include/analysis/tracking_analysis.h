// analysis/tracking_analysis.h — one reference/follower pair from poses to Ψ, errors and τ.
//
// Steps (thesis §4.6–4.8, generalised): rotate the follower into the reference frame
// (alignment.h), when fitting remove the constant orientation offset K, turn both into the HMD's
// axes (R_operator_ref) so the angles are the operator's (trace.h), convert both to six-axis
// traces, interpolate the follower onto the reference's time stamps where both have data, add the
// given or fitted constant position offsets (K already takes the orientation's), then compute Ψ,
// RMS and max error on that time base (angles on the rotations, tracking_metrics.h), and τ per
// axis on a uniform grid over the same interval.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <span>
#include <string>

#include "analysis/alignment.h"
#include "analysis/delay.h"
#include "analysis/trace.h"
#include "analysis/tracking_metrics.h"
#include "core/pose.h"
#include "core/result.h"

namespace periscope::analysis {

struct TrackingOptions {
  Eigen::Quaterniond R_ref_follower = Eigen::Quaterniond::Identity();
  // The reference frame's axes turned into the HMD's (a world rotation applied to both logs after
  // alignment): identity for a head log; R_base_hmd⁻¹ for two base-frame logs.
  Eigen::Quaterniond R_operator_ref = Eigen::Quaterniond::Identity();
  // Given offsets (angles shift the curves only, not the rotation errors); nullopt: fit the
  // position offsets and K (if fit_offsets).
  std::optional<AxisOffsets> offsets;
  bool fit_offsets = true;
  double delay_sample_hz = 250.0;  // the uniform grid τ is computed on
  // Axes the follower really logs (a displayed view has an orientation only); others are left
  // out of Ψ, the errors, the offsets and τ.
  std::array<bool, kAxisCount> compare_axes{true, true, true, true, true, true};
  DelayOptions delay;
};

struct TrackingResult {
  std::string title;
  PoseTrace reference;  // on its own times, restricted to the overlap
  PoseTrace follower;   // aligned, on the reference's times
  AxisOffsets offsets{};
  bool offsets_fitted = false;
  Eigen::Quaterniond orientation_offset = Eigen::Quaterniond::Identity();  // K, when fitted
  std::array<bool, kAxisCount> compared{true, true, true, true, true, true};
  TrackingMetrics metrics;
  RotationErrors rotation_errors;  // per reference sample, like `reference`
  std::array<DelayEstimate, kAxisCount> delay{};
  // Eq. 10 sums the six axes' delays; the median of the reliable axes is the better single figure.
  double tau_sum_reliable_s = 0.0;
  double tau_median_reliable_s = 0.0;
  int reliable_axes = 0;
};

// Errors: too few samples, no time overlap, or an interpolation precondition (named).
core::Result<TrackingResult> analyzeTracking(std::string title,
                                             std::span<const core::Pose> reference,
                                             std::span<const core::Pose> follower,
                                             const TrackingOptions& options = {});

}  // namespace periscope::analysis
