// analysis/src/tracking_analysis.cpp — the pair pipeline: align, interpolate, Ψ, τ.
#include "analysis/tracking_analysis.h"

#include <algorithm>

#include "analysis/src/interpolation.h"

namespace periscope::analysis {

core::Result<TrackingResult> analyzeTracking(std::string title,
                                             std::span<const core::Pose> reference,
                                             std::span<const core::Pose> follower,
                                             const TrackingOptions& options) {
  if (reference.size() < 2 || follower.size() < 2)
    return core::Error{title + ": needs at least two samples in each log (reference " +
                       std::to_string(reference.size()) + ", follower " +
                       std::to_string(follower.size()) + ")"};
  std::vector<core::Pose> rotated = rotateIntoFrame(follower, options.R_ref_follower);
  Eigen::Quaterniond K = Eigen::Quaterniond::Identity();
  if (!options.offsets && options.fit_offsets) {
    // Pair the poses at the reference's times inside the follower's span to fit K.
    std::vector<core::Pose> ref_in;
    std::vector<core::TimestampNs> at;
    for (const core::Pose& p : reference)
      if (p.time_ns >= rotated.front().time_ns && p.time_ns <= rotated.back().time_ns) {
        ref_in.push_back(p);
        at.push_back(p.time_ns);
      }
    if (ref_in.size() >= 2) {
      auto paired = interpolatePoses(rotated, at);
      if (!paired) return core::Error{title + ": " + paired.error().message};
      K = fitOrientationOffset(ref_in, *paired);
      rotated = removeOrientationOffset(rotated, K);
    }
  }
  const std::vector<core::Pose> ref_op = rotateWorld(reference, options.R_operator_ref);
  const std::vector<core::Pose> fol_op = rotateWorld(rotated, options.R_operator_ref);
  const PoseTrace ref_full = traceFromPoses("reference", ref_op);
  const PoseTrace fol_full = traceFromPoses("follower", fol_op);

  std::vector<core::TimestampNs> times_ns;
  std::vector<Eigen::Quaterniond> ref_q;
  for (const core::Pose& p : ref_op)
    if (p.time_ns >= fol_op.front().time_ns && p.time_ns <= fol_op.back().time_ns) {
      times_ns.push_back(p.time_ns);
      ref_q.push_back(p.orientation);
    }
  std::vector<double> times;
  for (core::TimestampNs t : times_ns) times.push_back(core::nsToS(t));
  if (times.size() < 2)
    return core::Error{title + ": the two logs do not overlap in time (reference " +
                       std::to_string(ref_full.time_s.front()) + "–" +
                       std::to_string(ref_full.time_s.back()) + " s, follower " +
                       std::to_string(fol_full.time_s.front()) + "–" +
                       std::to_string(fol_full.time_s.back()) + " s)"};

  TrackingResult r;
  r.title = std::move(title);
  r.orientation_offset = K;
  r.compared = options.compare_axes;
  auto ref = resampleTrace(ref_full, times);  // exact: the reference's own times
  if (!ref) return core::Error{r.title + ": " + ref.error().message};
  auto fol = resampleTrace(fol_full, times);
  if (!fol) return core::Error{r.title + ": " + fol.error().message};
  r.reference = std::move(*ref);

  if (options.offsets) {
    r.offsets = *options.offsets;
  } else if (options.fit_offsets) {
    r.offsets = fitConstantOffset(r.reference, *fol);
    for (std::size_t a = 3; a < kAxisCount; ++a) r.offsets[a] = 0.0;  // K took them
    r.offsets_fitted = true;
  }
  for (std::size_t a = 0; a < kAxisCount; ++a)
    if (!r.compared[a]) r.offsets[a] = 0.0;
  r.follower = applyOffset(std::move(*fol), r.offsets);
  r.metrics = trackingMetrics(r.reference, r.follower);
  auto fol_at = interpolatePoses(fol_op, times_ns);
  if (!fol_at) return core::Error{r.title + ": " + fol_at.error().message};
  std::vector<Eigen::Quaterniond> fol_q;
  fol_q.reserve(fol_at->size());
  for (const core::Pose& p : *fol_at) fol_q.push_back(p.orientation);
  r.rotation_errors = rotationErrors(ref_q, fol_q);
  applyRotationErrors(r.metrics, times, r.rotation_errors);
  r.metrics.psi_total = 0.0;
  for (std::size_t a = 0; a < kAxisCount; ++a) {
    if (!r.compared[a]) r.metrics.axis[a] = AxisError{};
    r.metrics.psi_total += r.metrics.axis[a].psi;
  }

  // τ on a uniform grid: cross-correlation assumes evenly spaced samples.
  const std::vector<double> grid =
      uniformTimes(times.front(), times.back(), options.delay_sample_hz);
  auto ref_grid = resampleTrace(ref_full, grid);
  auto fol_grid = resampleTrace(fol_full, grid);
  if (!ref_grid || !fol_grid)
    return core::Error{r.title + ": " + (!ref_grid ? ref_grid.error() : fol_grid.error()).message};
  std::vector<double> reliable;
  for (std::size_t a = 0; a < kAxisCount; ++a) {
    if (!r.compared[a]) {
      r.delay[a].reason = "not logged by the follower";
      continue;
    }
    r.delay[a] = estimateDelay(ref_grid->axis[a], fol_grid->axis[a], 1.0 / options.delay_sample_hz,
                               options.delay);
    if (r.delay[a].reliable) reliable.push_back(r.delay[a].delay_s);
  }
  r.reliable_axes = static_cast<int>(reliable.size());
  for (double d : reliable) r.tau_sum_reliable_s += d;
  if (!reliable.empty()) {
    std::sort(reliable.begin(), reliable.end());
    const std::size_t n = reliable.size();
    r.tau_median_reliable_s =
        n % 2 ? reliable[n / 2] : 0.5 * (reliable[n / 2 - 1] + reliable[n / 2]);
  }
  return r;
}

}  // namespace periscope::analysis
