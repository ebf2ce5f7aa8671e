// audio/drift_controller.cpp — PI drift loop with a wide-then-narrow bandwidth schedule.
#include "audio/drift_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace periscope::audio {

double DriftController::update(double error_frames, double dt_s) {
  const double bandwidth_hz = locked() ? s_.narrow_bandwidth_hz : s_.wide_bandwidth_hz;
  since_lock_s_ += dt_s;
  const double w = 2.0 * std::numbers::pi * bandwidth_hz;
  const double alpha = 1.0 - std::exp(-8.0 * w * dt_s);
  filtered_error_ =
      primed_ ? filtered_error_ + alpha * (error_frames - filtered_error_) : error_frames;
  primed_ = true;
  error_frames = filtered_error_;
  const double kp = 2.0 * s_.damping * w / s_.input_rate_hz;
  const double ki = w * w / s_.input_rate_hz;
  // Integrator clamped too, so a long saturation does not wind it up.
  integral_ =
      std::clamp(integral_ + ki * error_frames * dt_s, -s_.max_correction, s_.max_correction);
  return std::clamp(kp * error_frames + integral_, -s_.max_correction, s_.max_correction);
}

}  // namespace periscope::audio
