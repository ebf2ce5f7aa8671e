// tracking/synthetic_head_motion.h — seeded, repeatable head motion for tests, benches, demo.
//
// Natural motion is a sum of slow sinusoids (yaw ±40°, pitch ±17°, roll ±9°, translation a few
// cm, peak speeds around 60 °/s); fast segments are quick turns (30–90° in yaw, a third of it in
// pitch) with a raised-cosine speed profile whose peak is up to `peak_speed_deg_s`, each turn
// followed by a turn back a period later; dropouts are stretches (50–400 ms) with no tracking.
// Everything is a pure function of (seed, time): any thread may call it, samples never depend
// on the order of calls. Time is relative to the start of the motion (0 = start). HMD frame.
#pragma once

#include <cstdint>

#include "core/pose.h"

namespace periscope::tracking {

struct SyntheticMotionOptions {
  std::uint64_t seed = 1;
  bool fast_segments = true;
  double peak_speed_deg_s = 600.0;
  bool dropouts = false;
  double noise_deg = 0.0;  // white orientation noise of measured(), 1 sigma
};

class SyntheticHeadMotion {
 public:
  explicit SyntheticHeadMotion(const SyntheticMotionOptions& options);

  core::Pose truth(core::DurationNs t_ns) const;     // noise-free
  core::Pose measured(core::DurationNs t_ns) const;  // truth plus seeded noise
  bool inFastSegment(core::DurationNs t_ns) const;
  bool tracking(core::DurationNs t_ns) const;  // false inside a dropout

  static constexpr double kFastPeriodS = 3.0;     // one quick turn per period
  static constexpr double kDropoutPeriodS = 7.0;  // at most one dropout per period

 private:
  struct Turn {
    double start_s, duration_s, yaw_deg, pitch_deg;
  };
  Turn turnInPeriod(std::int64_t period) const;

  SyntheticMotionOptions options_;
  double phase_[10];  // of the natural sinusoids
  double freq_hz_[10];
};

}  // namespace periscope::tracking
