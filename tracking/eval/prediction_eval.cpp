// tracking/eval/prediction_eval.cpp — RMS and max angular error per horizon.
#include "tracking/prediction_eval.h"

#include <algorithm>
#include <cmath>

#include "tracking/pose_predictor.h"

namespace periscope::tracking {
namespace {

struct Accumulator {
  double sum_sq = 0.0, max = 0.0;
  std::size_t n = 0;
  void add(double err_deg) {
    sum_sq += err_deg * err_deg;
    max = std::max(max, err_deg);
    ++n;
  }
  AngularErrorStats stats() const {
    return {n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0, max, n};
  }
};

}  // namespace

std::vector<HorizonErrors> evaluatePrediction(const PredictionConfig& config,
                                              const std::vector<core::Pose>& samples,
                                              const std::vector<Eigen::Vector3d>* gyro_rad_s,
                                              const TruthAt& truth,
                                              const std::vector<double>& horizons_ms,
                                              double warmup_s) {
  PosePredictor predictor(config);
  NaivePredictor naive;
  std::vector<Accumulator> acc_pred(horizons_ms.size()), acc_naive(horizons_ms.size());
  std::vector<std::size_t> worse(horizons_ms.size(), 0);
  std::vector<core::DurationNs> horizons_ns;
  for (double h : horizons_ms) horizons_ns.push_back(core::msToNs(h));
  const core::TimestampNs scored_from =
      samples.empty() ? 0 : samples.front().time_ns + core::sToNs(warmup_s);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const core::Pose& s = samples[i];
    if (gyro_rad_s)
      predictor.addSample(s, (*gyro_rad_s)[i]);
    else
      predictor.addSample(s);
    naive.addSample(s);
    if (s.time_ns < scored_from) continue;
    for (std::size_t k = 0; k < horizons_ns.size(); ++k) {
      const core::TimestampNs target = s.time_ns + horizons_ns[k];
      const auto want = truth(target);
      if (!want) continue;
      const double err_deg = core::radToDeg(
          core::angularDistanceRad(predictor.predictAt(target)->orientation, want->orientation));
      const double naive_deg = core::radToDeg(
          core::angularDistanceRad(naive.predictAt(target).orientation, want->orientation));
      acc_pred[k].add(err_deg);
      acc_naive[k].add(naive_deg);
      // A tie (both exact, or the blend all on the finite difference) is not worse.
      if (err_deg > naive_deg + 1e-9) ++worse[k];
    }
  }
  std::vector<HorizonErrors> out;
  for (std::size_t k = 0; k < horizons_ms.size(); ++k) {
    const double n = static_cast<double>(std::max<std::size_t>(acc_pred[k].n, 1));
    out.push_back({horizons_ms[k], acc_pred[k].stats(), acc_naive[k].stats(),
                   static_cast<double>(worse[k]) / n, predictor.glitchCount(),
                   predictor.repeatCount()});
  }
  return out;
}

std::vector<HorizonErrors> evaluatePrediction(const PredictionConfig& config,
                                              const HeadMotionTrace& trace,
                                              const std::vector<double>& horizons_ms,
                                              bool with_gyro) {
  std::vector<core::Pose> poses;
  std::vector<Eigen::Vector3d> gyro;
  poses.reserve(trace.samples().size());
  for (const auto& s : trace.samples()) {
    poses.push_back(s.measured);
    gyro.push_back(s.gyro_rad_s);
  }
  return evaluatePrediction(
      config, poses, with_gyro ? &gyro : nullptr,
      [&trace](core::TimestampNs t) -> std::optional<core::Pose> { return trace.truth(t); },
      horizons_ms);
}

}  // namespace periscope::tracking
