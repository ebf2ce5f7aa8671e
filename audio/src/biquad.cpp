// audio/biquad.cpp — Butterworth high-pass design by the pre-warped bilinear transform.
#include "audio/biquad.h"

#include <cassert>
#include <cmath>
#include <complex>
#include <numbers>

namespace periscope::audio {

BiquadCoefficients butterworthHighPass(double cutoff_hz, double sample_rate_hz) {
  assert(cutoff_hz > 0.0 && cutoff_hz < sample_rate_hz / 2 &&
         "high-pass cutoff must be in (0, fs/2)");
  const double k = std::tan(std::numbers::pi * cutoff_hz / sample_rate_hz);
  const double q = std::numbers::sqrt2 / 2.0;  // Butterworth: maximally flat
  const double norm = 1.0 / (1.0 + k / q + k * k);
  BiquadCoefficients c;
  c.b0 = norm;
  c.b1 = -2.0 * norm;
  c.b2 = norm;
  c.a1 = 2.0 * (k * k - 1.0) * norm;
  c.a2 = (1.0 - k / q + k * k) * norm;
  return c;
}

double magnitudeDb(const BiquadCoefficients& c, double frequency_hz, double sample_rate_hz) {
  const double w = 2.0 * std::numbers::pi * frequency_hz / sample_rate_hz;
  const std::complex<double> z1 = std::polar(1.0, -w);
  const std::complex<double> z2 = z1 * z1;
  const auto h = (c.b0 + c.b1 * z1 + c.b2 * z2) / (1.0 + c.a1 * z1 + c.a2 * z2);
  return 20.0 * std::log10(std::abs(h));
}

double butterworthHighPassTargetDb(double cutoff_hz, double frequency_hz) {
  const double r = cutoff_hz / frequency_hz;
  return -10.0 * std::log10(1.0 + r * r * r * r);
}

}  // namespace periscope::audio
