// audio/biquad.h — 2nd-order Butterworth high-pass: design, exact response, and a per-channel
// filter.
//
// Designed by the bilinear transform with pre-warping, so the digital cutoff is exactly the
// analog one (-3.01 dB at cutoff_hz). The state is double: at 100 Hz / 48 kHz the poles sit
// close to z = 1 and float state would add audible noise. process() never allocates.
#pragma once

namespace periscope::audio {

struct BiquadCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  // numerator
  double a1 = 0.0, a2 = 0.0;            // denominator (a0 normalised to 1)
};

// Requires 0 < cutoff_hz < sample_rate_hz / 2 (validated by the config, asserted here).
BiquadCoefficients butterworthHighPass(double cutoff_hz, double sample_rate_hz);

// |H(e^jw)| of `c` at `frequency_hz`, in dB (the design's own response).
double magnitudeDb(const BiquadCoefficients& c, double frequency_hz, double sample_rate_hz);

// The analog prototype's response, 1 / sqrt(1 + (fc/f)^4), in dB: what the design aims at.
double butterworthHighPassTargetDb(double cutoff_hz, double frequency_hz);

// Transposed direct form II, one channel.
class Biquad {
 public:
  explicit Biquad(const BiquadCoefficients& c = {}) : c_(c) {}
  float process(float x) {
    const double y = c_.b0 * x + s1_;
    s1_ = c_.b1 * x - c_.a1 * y + s2_;
    s2_ = c_.b2 * x - c_.a2 * y;
    // Flush tiny states so silence does not decay into slow denormal arithmetic.
    if (s1_ < 1e-30 && s1_ > -1e-30) s1_ = 0.0;
    if (s2_ < 1e-30 && s2_ > -1e-30) s2_ = 0.0;
    return static_cast<float>(y);
  }
  void reset() { s1_ = s2_ = 0.0; }

 private:
  BiquadCoefficients c_;
  double s1_ = 0.0, s2_ = 0.0;
};

}  // namespace periscope::audio
