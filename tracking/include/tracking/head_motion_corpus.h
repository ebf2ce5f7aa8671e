// tracking/head_motion_corpus.h — seeded head-motion traces for judging pose prediction.
//
// Independent of the synthetic head (synthetic_head_motion.h) on purpose: predictors are tuned
// and judged here, on motion the demo source never produces. Four classes, each a pure function
// of (class, seed) for the truth, sampled at a tracker's rate with small timing jitter and white
// orientation noise (per axis, 1 sigma); a gyro-like angular velocity (truth plus noise) comes
// with every sample for predictors that can use one.
//  - natural: a few sines per axis, 0.1–1.5 Hz, 5–25° (slow components carry the large
//    amplitudes; each component peaks at most at 60 °/s)
//  - fast: side-to-side yaw at 1.5–2.7 Hz, every swing peaking at 320–650 °/s, amplitude and
//    rate drifting
//  - turns: minimum-jerk turns of 30–90° peaking at 300–600 °/s between 0.3–1.2 s fixations
//  - tremor: a held pose with 4–12 Hz tremor of 0.05–0.3° and slow drift
// The naive baseline every predictor must beat is here too: constant angular velocity from a
// plain finite difference over the last 10 ms of samples.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/pose.h"

namespace periscope::tracking {

enum class MotionClass { kNatural, kFast, kTurns, kTremor };
constexpr std::array<MotionClass, 4> kMotionClasses{MotionClass::kNatural, MotionClass::kFast,
                                                    MotionClass::kTurns, MotionClass::kTremor};
std::string_view motionClassName(MotionClass c);

struct CorpusTraceOptions {
  MotionClass motion = MotionClass::kNatural;
  std::uint64_t seed = 1;
  double rate_hz = 500.0;
  double noise_deg = 0.01;        // orientation noise per axis, 1 sigma
  double gyro_noise_deg_s = 0.3;  // angular velocity noise per axis, 1 sigma
  double duration_s = 20.0;
};

struct CorpusSample {
  core::Pose measured;         // truth plus noise, at the sample time
  Eigen::Vector3d gyro_rad_s;  // world-frame angular velocity, truth plus noise
};

class HeadMotionTrace {
 public:
  explicit HeadMotionTrace(const CorpusTraceOptions& options);

  const std::vector<CorpusSample>& samples() const { return samples_; }
  core::Pose truth(core::TimestampNs t_ns) const;  // noise-free, any time in the trace
  const CorpusTraceOptions& options() const { return options_; }

  struct Sine {
    double amplitude_rad, freq_hz, phase_rad;
  };

 private:
  struct Turn {
    double start_s, duration_s;
    Eigen::Vector3d from_rad, to_rad;  // yaw, pitch, roll
  };
  Eigen::Vector3d anglesRad(double t_s) const;  // yaw, pitch, roll

  CorpusTraceOptions options_;
  std::array<std::vector<Sine>, 3> sines_;  // background per axis (yaw, pitch, roll)
  std::vector<Turn> turns_;
  // fast: amplitude and frequency knots, one per second, interpolated with raised cosines
  std::vector<double> fast_amplitude_rad_, fast_freq_hz_, fast_phase_rad_;
  std::vector<CorpusSample> samples_;
};

// Constant angular velocity from the finite difference between the newest sample and the one
// nearest `window_ms` before it; the yardstick every predictor has to beat.
class NaivePredictor {
 public:
  explicit NaivePredictor(double window_ms = 10.0) : window_ns_(core::msToNs(window_ms)) {}
  void addSample(const core::Pose& sample);
  core::Pose predictAt(core::TimestampNs target_ns) const;

 private:
  core::DurationNs window_ns_;
  std::array<core::Pose, 64> ring_{};  // the newest samples, enough for 10 ms at 5 kHz
  std::size_t count_ = 0;
};

}  // namespace periscope::tracking
