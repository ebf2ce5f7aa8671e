// audio/drift_controller.h — PI loop that turns ring-buffer fill error into a resampling
// correction.
//
// The plant: with input rate Fs_in, producer clock off by d (relative) and consumption sped up by
// c, the fill error e (frames) moves as de/dt = Fs_in * (d - c). A PI law c = Kp e + I,
// dI/dt = Ki e gives a second-order loop with natural frequency w = 2 pi B and damping zeta:
// Kp = 2 zeta w / Fs_in, Ki = w^2 / Fs_in; the integrator converges to the clock drift d.
// Bandwidth is wide (fast lock) for lock_time_s after start or a resync, then narrow (so buffer
// jitter does not modulate the pitch) — zita-ajbridge's 1 Hz for 4 s, then 0.05 Hz. The
// correction is clamped to +-max_correction. The error first passes a one-pole low-pass at
// 8x the loop bandwidth: callback timestamps jitter by a fraction of a block, and unfiltered
// that jitter would go straight through Kp into the pitch. Pure arithmetic; safe in a callback.
#pragma once

namespace periscope::audio {

struct DriftControllerSettings {
  double input_rate_hz = 48000.0;
  double wide_bandwidth_hz = 1.0;
  double narrow_bandwidth_hz = 0.05;
  double lock_time_s = 4.0;
  double damping = 0.707;
  double max_correction = 0.05;  // relative speed-up of consumption, +-5 %
};

class DriftController {
 public:
  explicit DriftController(const DriftControllerSettings& s) : s_(s) {}

  // One consumer block: fill error (frames, positive = too full) and the block's duration.
  // Returns the correction c: consume (1 + c) input frames per nominal input frame.
  double update(double error_frames, double dt_s);

  // Back to wide bandwidth (after a resync); the drift estimate is kept, the filter restarts.
  void relock() {
    since_lock_s_ = 0.0;
    primed_ = false;
  }
  // Forgets the drift estimate too (a new target: what the old one taught may be wound up by
  // underruns at a target that was too small).
  void reset() {
    integral_ = 0.0;
    relock();
  }
  bool locked() const { return since_lock_s_ >= s_.lock_time_s; }
  double driftEstimate() const { return integral_; }  // the producer's relative clock error
  double filteredErrorFrames() const { return filtered_error_; }

 private:
  DriftControllerSettings s_;
  double integral_ = 0.0;
  double filtered_error_ = 0.0;
  bool primed_ = false;  // the filter starts at the first error, not at 0
  double since_lock_s_ = 0.0;
};

}  // namespace periscope::audio
