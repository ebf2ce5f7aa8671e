// audio/delay_estimate.h — round-trip delay by cross-correlating a known test signal (pure).
//
// The test signal is a Hann-windowed linear chirp, 200 Hz -> 6 kHz on the left and 6 kHz ->
// 200 Hz on the right: the two barely correlate with each other, so the same measurement also
// tells whether left came back on left. The correlation peak is broad enough (band-limited
// signal) for parabolic interpolation p = (a - c) / (2 (a - 2b + c)) to give sub-sample delay.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace periscope::audio {

struct TestSignalSettings {
  double sample_rate_hz = 48000.0;
  double duration_s = 0.25;
  double amplitude = 0.5;  // peak, linear full scale
};

// Sample `frame` of channel 0 (left, up-chirp) or 1 (right, down-chirp), `delay_frames` later
// than the signal's start (fractional delays are exact: the chirp is evaluated analytically).
double testSignalSample(const TestSignalSettings& s, int channel, double frame,
                        double delay_frames = 0.0);
// Whole test signal of one channel, mono.
std::vector<float> testSignal(const TestSignalSettings& s, int channel);
std::size_t testSignalFrames(const TestSignalSettings& s);

struct DelayEstimate {
  bool found = false;           // normalised peak >= 0.5
  double delay_frames = 0.0;    // sub-sample lag of `reference` within `recording`
  double peak = 0.0;            // normalised correlation coefficient at the peak, [0, 1]
  double peak_to_sidelobe = 0;  // peak over the largest value more than 2 ms from it
};

// Searches lags 0..max_lag_frames of `reference` within `recording` (both mono).
DelayEstimate estimateDelay(std::span<const float> reference, std::span<const float> recording,
                            std::size_t max_lag_frames, double sample_rate_hz);

}  // namespace periscope::audio
