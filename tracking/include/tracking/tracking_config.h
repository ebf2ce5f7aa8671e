// tracking/tracking_config.h — the [pose] and [prediction] sections.
//
// Values are range-checked once by the binders; the code behind them assumes they are valid.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/config.h"

namespace periscope::tracking {

// Where the head pose comes from (pose.source).
enum class PoseSourceKind { kOpenHmd, kLog, kSynthetic, kOpenXr };
inline constexpr core::EnumNames<PoseSourceKind, 4> kPoseSourceNames{
    {{"openhmd", PoseSourceKind::kOpenHmd},
     {"log", PoseSourceKind::kLog},
     {"synthetic", PoseSourceKind::kSynthetic},
     {"openxr", PoseSourceKind::kOpenXr}}};
// How a pose log is replayed: realtime follows the clock; stepped advances a fixed step per read.
enum class ReplayMode { kRealtime, kStepped };
inline constexpr core::EnumNames<ReplayMode, 2> kReplayModeNames{
    {{"realtime", ReplayMode::kRealtime}, {"stepped", ReplayMode::kStepped}}};
// The predictor's orientation model (prediction.model).
enum class PredictionModel { kKalman, kConstantVelocity };
inline constexpr core::EnumNames<PredictionModel, 2> kPredictionModelNames{
    {{"kalman", PredictionModel::kKalman},
     {"constant_velocity", PredictionModel::kConstantVelocity}}};

struct PoseConfig {
  PoseSourceKind source = PoseSourceKind::kSynthetic;
  // openhmd: a device whose product name contains `openhmd_device_name`, else by index; index
  // -1 (the default) picks the first headset: HMD class, not a Null or External device.
  int openhmd_device_index = -1;
  std::string openhmd_device_name;  // e.g. "HMD Null Device", "Rift (DK2)"; empty: by index
  // The automatic pick found no headset: run on the synthetic head (saying so) instead of
  // failing. `periscope run --pose openhmd` turns it off.
  bool openhmd_fallback = true;
  // log: file to replay (Periscope CSV or the thesis's "t x y z q1 q2 q3 q4" format).
  std::string log_file;
  ReplayMode log_mode = ReplayMode::kRealtime;  // stepped: log_step_ms per read
  double log_step_ms = 10.0;
  bool log_loop = false;  // restart at the end instead of holding the last pose
  // synthetic
  std::int64_t synthetic_seed = 1;
  bool synthetic_fast_segments = true;  // quick turns, peak up to synthetic_peak_speed_deg_s
  double synthetic_peak_speed_deg_s = 600.0;
  bool synthetic_dropouts = false;    // seeded tracking dropouts (no fresh sample)
  double synthetic_noise_deg = 0.01;  // white orientation noise per sample, 1 sigma
  double synthetic_rate_hz = 500.0;   // sensor sample rate the generator imitates
};
void bindPoseConfig(core::ConfigBinder& b, PoseConfig& c);
// Cross-field rules of [pose]: a log source needs its log_file.
void validate(const PoseConfig& c, core::ConfigErrors& errors);

// Defaults are the measured best on the head-motion corpus (docs/prediction.md).
struct PredictionConfig {
  double horizon_ms = 40.0;       // the thesis's best setting (§6.6)
  bool use_acceleration = false;  // constant_velocity: constant angular acceleration as well
  double smoothing_ms = 8.0;      // constant_velocity: velocity filter; both: position velocity
  PredictionModel model = PredictionModel::kKalman;
  // kalman
  double measurement_noise_deg = 0.0;   // orientation noise per axis, 1 sigma; 0: estimated
  double jerk_density_deg2_s5 = 3.0e5;  // spectral density of the model's white jerk
  double innovation_gain = 2.0;         // it grows by (recent innovation / expected)^this, if > 1
  double innovation_window_ms = 60.0;   // over which that ratio is averaged
  double jerk_speed_scale_deg_s = 0.0;  // and by (1 + (speed / this)²); 0: not with speed
  bool harmonic = true;                 // extrapolate as an oscillation at the recent frequency
  double frequency_window_ms = 150.0;   // over which that frequency is estimated
  double acceleration_decay_ms = 60.0;  // not harmonic: acceleration fades; 0: not used
  // blending: a second, fast-tracking filter and the finite difference, weighted by how well
  // each predicted the last `blend_window_ms` of samples
  double fast_jerk_density_deg2_s5 = 3.0e7;  // the second filter's jerk; 0: one filter only
  bool blend_finite_difference = true;       // the naive 10 ms difference is a candidate too
  double finite_difference_ms = 10.0;        // its window
  bool blend_smooth_velocity = false;        // the smooth filter at constant velocity too
  double blend_window_ms = 50.0;             // over which each model's error is averaged
  double blend_sharpness = 1.5;              // weight ∝ (mean squared error)^-this
  // where errors are measured: a short and a long horizon, weights interpolated in between
  std::array<double, 2> blend_horizons_ms{20.0, 80.0};
  // the blend scores itself against the finite difference over this long and moves its
  // prediction toward that one as far as the least-squares weight says (Bates & Granger 1969);
  // 0: the blend as it is
  double shrink_window_ms = 3000.0;
  bool use_gyro = true;           // fuse a source's angular velocity when it gives one
  double gyro_noise_deg_s = 0.3;  // its noise per axis, 1 sigma
  // both models: a step faster than this (over its interval + 10 ms of timing slack) is a
  // tracking glitch, not head motion (peak voluntary yaw ~780 deg/s); 0: every step is taken
  double max_head_speed_deg_s = 1500.0;
  double glitch_restart_ms = 150.0;    // glitches for this long: the pose jumped; start again
  bool ignore_repeated_poses = false;  // true: an exact repeat of the previous pose is skipped
};
void bindPredictionConfig(core::ConfigBinder& b, PredictionConfig& c);
// Cross-field rules of [prediction]: the blend horizons [short, long] in that order.
void validate(const PredictionConfig& c, core::ConfigErrors& errors);

}  // namespace periscope::tracking
