// tracking/prediction_eval.h — scores a predictor and the naive baseline against a truth.
//
// Each sample is fed in time order; after each one (past a warm-up) both predictors predict
// every horizon ahead and the angle to the truth at that time is accumulated. Used by the
// tests, bench/ and `periscope predict` (where the truth is the log itself, interpolated).
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "core/pose.h"
#include "tracking/head_motion_corpus.h"
#include "tracking/tracking_config.h"

namespace periscope::tracking {

struct AngularErrorStats {
  double rms_deg = 0.0;
  double max_deg = 0.0;
  std::size_t count = 0;
};

struct HorizonErrors {
  double horizon_ms = 0.0;
  AngularErrorStats predictor;  // the configured PosePredictor
  AngularErrorStats naive;      // NaivePredictor (10 ms finite difference)
  // Of the scored samples, the share where the predictor's error exceeds the naive one's.
  double worse_than_naive_share = 0.0;
  // Over the whole trace (the same in every horizon): samples the predictor dropped as
  // glitches and ignored as stale repeats (PosePredictor::glitchCount, repeatCount).
  std::size_t glitches = 0, repeats = 0;
};

// nullopt where the truth is unknown (past the end of a log): that prediction is not scored.
using TruthAt = std::function<std::optional<core::Pose>(core::TimestampNs)>;

// `gyro_rad_s`, when not null, holds one angular velocity per sample for the predictor.
std::vector<HorizonErrors> evaluatePrediction(const PredictionConfig& config,
                                              const std::vector<core::Pose>& samples,
                                              const std::vector<Eigen::Vector3d>* gyro_rad_s,
                                              const TruthAt& truth,
                                              const std::vector<double>& horizons_ms,
                                              double warmup_s = 0.5);

// On a corpus trace, against its noise-free truth; the gyro only if `with_gyro`.
std::vector<HorizonErrors> evaluatePrediction(const PredictionConfig& config,
                                              const HeadMotionTrace& trace,
                                              const std::vector<double>& horizons_ms,
                                              bool with_gyro = false);

}  // namespace periscope::tracking
