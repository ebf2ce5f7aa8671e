// tracking/src/tracking_config.cpp — keys, ranges and docs of the [pose] and [prediction] sections.
#include "tracking/tracking_config.h"

#include <fmt/format.h>

namespace periscope::tracking {

void bindPoseConfig(core::ConfigBinder& b, PoseConfig& c) {
  b.choice("source", c.source, kPoseSourceNames,
           "Head pose source: a headset through OpenHMD, a recorded log, generated motion, or "
           "the OpenXR runtime (with display.mode = \"openxr\")");
  b.value("openhmd_device_index", c.openhmd_device_index, {-1, 63},
          "openhmd: device index in OpenHMD's probe list (used when the name is empty); -1: the "
          "first headset (HMD class, not a Null or External device)");
  b.value("openhmd_device_name", c.openhmd_device_name,
          "openhmd: pick the first device whose product name contains this text");
  b.value("openhmd_fallback", c.openhmd_fallback,
          "openhmd with index -1: when no headset is found, say so and use the synthetic head "
          "instead of failing (periscope run --pose openhmd sets false)");
  b.value("log_file", c.log_file,
          "log: pose log to replay (periscope record-pose CSV or the thesis's format)");
  b.choice("log_mode", c.log_mode, kReplayModeNames,
           "log: follow the clock, or advance log_step_ms per read (tests, analysis)");
  b.value("log_step_ms", c.log_step_ms, {0.1, 1000.0}, "log: replay step per read in stepped mode");
  b.value("log_loop", c.log_loop, "log: start again at the end instead of holding the last pose");
  b.value("synthetic_seed", c.synthetic_seed, {0, INT64_MAX},
          "synthetic: seed; the same seed gives the same motion");
  b.value("synthetic_fast_segments", c.synthetic_fast_segments,
          "synthetic: add quick head turns to the slow natural motion");
  b.value("synthetic_peak_speed_deg_s", c.synthetic_peak_speed_deg_s, {10.0, 1000.0},
          "synthetic: peak angular speed of the quick turns, degrees per second");
  b.value("synthetic_dropouts", c.synthetic_dropouts,
          "synthetic: seeded tracking dropouts (50-400 ms with no fresh sample)");
  b.value("synthetic_noise_deg", c.synthetic_noise_deg, {0.0, 5.0},
          "synthetic: orientation noise per sample, degrees (1 sigma)");
  b.value("synthetic_rate_hz", c.synthetic_rate_hz, {10.0, 2000.0},
          "synthetic: sample rate of the imitated tracker, hertz");
}

void bindPredictionConfig(core::ConfigBinder& b, PredictionConfig& c) {
  b.value("horizon_ms", c.horizon_ms, {0.0, 100.0},
          "How far ahead the head pose is extrapolated, milliseconds (thesis best: 40)");
  b.value("use_acceleration", c.use_acceleration,
          "Extrapolate with constant angular acceleration instead of constant velocity");
  b.value("smoothing_ms", c.smoothing_ms, {0.0, 200.0},
          "Time constant of the velocity low-pass (constant_velocity; position in both), ms");
  b.choice("model", c.model, kPredictionModelNames,
           "Orientation model: Kalman filter (measured best, docs/prediction.md) or the low-passed "
           "constant velocity");
  b.value("measurement_noise_deg", c.measurement_noise_deg, {0.0, 5.0},
          "kalman: orientation noise per axis, 1 sigma, degrees; 0 estimates it from the samples");
  b.value("jerk_density_deg2_s5", c.jerk_density_deg2_s5, {1.0, 1.0e10},
          "kalman: spectral density of the white jerk the motion model assumes, deg^2/s^5");
  b.value("innovation_gain", c.innovation_gain, {0.0, 6.0},
          "kalman: the jerk density grows by (recent innovation / expected)^this when above 1");
  b.value("innovation_window_ms", c.innovation_window_ms, {0.0, 2000.0},
          "kalman: averaging time of that innovation ratio, milliseconds");
  b.value("jerk_speed_scale_deg_s", c.jerk_speed_scale_deg_s, {0.0, 10000.0},
          "kalman: the jerk density also grows by 1 + (speed / this)^2; 0: not with speed");
  b.value("harmonic", c.harmonic,
          "kalman: extrapolate as an oscillation at the motion's recent frequency (a quarter "
          "period at most) instead of fading acceleration");
  b.value("frequency_window_ms", c.frequency_window_ms, {1.0, 5000.0},
          "kalman: averaging time of that frequency estimate, milliseconds");
  b.value("acceleration_decay_ms", c.acceleration_decay_ms, {0.0, 10000.0},
          "kalman without harmonic: time constant the acceleration fades with over the horizon, "
          "ms; 0: velocity only");
  b.value("fast_jerk_density_deg2_s5", c.fast_jerk_density_deg2_s5, {0.0, 1.0e10},
          "kalman: jerk density of a second, fast-tracking filter blended in; 0: one filter");
  b.value("blend_finite_difference", c.blend_finite_difference,
          "kalman: blend in constant velocity from a plain finite difference as well");
  b.value("finite_difference_ms", c.finite_difference_ms, {0.5, 100.0},
          "kalman: window of that finite difference, milliseconds");
  b.value("blend_smooth_velocity", c.blend_smooth_velocity,
          "kalman: blend in the smooth filter's constant-velocity extrapolation as well");
  b.value("blend_window_ms", c.blend_window_ms, {1.0, 10000.0},
          "kalman: averaging time of each blended model's squared prediction error, ms");
  b.value("blend_sharpness", c.blend_sharpness, {0.0, 20.0},
          "kalman: a blended model's weight is its mean squared error to the power -this");
  b.value("blend_horizons_ms", c.blend_horizons_ms, {1.0, 200.0},
          "kalman: [short, long] horizons the blended models are scored at, ms; a prediction "
          "between them takes weights interpolated in log horizon");
  b.value("shrink_window_ms", c.shrink_window_ms, {0.0, 100000.0},
          "kalman: averaging time over which the blend's own prediction is scored against the "
          "finite difference's; the prediction moves toward the finite difference by the "
          "least-squares weight of the two, ms; 0: not");
  b.value("use_gyro", c.use_gyro,
          "kalman: fuse the pose source's angular velocity when it reports one");
  b.value("gyro_noise_deg_s", c.gyro_noise_deg_s, {0.001, 100.0},
          "kalman: that angular velocity's noise per axis, 1 sigma, degrees per second");
  b.value("max_head_speed_deg_s", c.max_head_speed_deg_s, {0.0, 100000.0},
          "A sample step faster than this (deg/s, over its interval + 10 ms) is a tracking "
          "glitch: dropped and counted; 0: every step is taken");
  b.value("glitch_restart_ms", c.glitch_restart_ms, {1.0, 10000.0},
          "Glitches persisting this long (ms) mean the pose really jumped: the filters restart");
  b.value("ignore_repeated_poses", c.ignore_repeated_poses,
          "A sample repeating the previous pose exactly is a stale frame: not fed to the filters");
}

void validate(const PoseConfig& c, core::ConfigErrors& errors) {
  if (c.source == PoseSourceKind::kLog)
    errors.require(!c.log_file.empty(), "pose.log_file", "is empty but pose.source = \"log\"");
}

void validate(const PredictionConfig& c, core::ConfigErrors& errors) {
  errors.require(c.blend_horizons_ms[0] <= c.blend_horizons_ms[1], "prediction.blend_horizons_ms",
                 fmt::format("[{}, {}]: the short horizon is above the long one",
                             c.blend_horizons_ms[0], c.blend_horizons_ms[1]));
}

}  // namespace periscope::tracking
