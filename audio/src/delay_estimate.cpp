// audio/delay_estimate.cpp — chirp test signal and normalised cross-correlation delay search.
#include "audio/delay_estimate.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace periscope::audio {

namespace {
constexpr double kLowHz = 200.0;
constexpr double kHighHz = 6000.0;
}  // namespace

std::size_t testSignalFrames(const TestSignalSettings& s) {
  return static_cast<std::size_t>(std::lround(s.duration_s * s.sample_rate_hz));
}

double testSignalSample(const TestSignalSettings& s, int channel, double frame,
                        double delay_frames) {
  const double t = (frame - delay_frames) / s.sample_rate_hz;
  if (t < 0.0 || t >= s.duration_s) return 0.0;
  const double f0 = channel == 0 ? kLowHz : kHighHz;
  const double f1 = channel == 0 ? kHighHz : kLowHz;
  const double k = (f1 - f0) / s.duration_s;  // Hz per second
  const double phase = 2.0 * std::numbers::pi * (f0 * t + 0.5 * k * t * t);
  const double window = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * t / s.duration_s);
  return s.amplitude * window * std::sin(phase);
}

std::vector<float> testSignal(const TestSignalSettings& s, int channel) {
  std::vector<float> out(testSignalFrames(s));
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<float>(testSignalSample(s, channel, static_cast<double>(i)));
  return out;
}

DelayEstimate estimateDelay(std::span<const float> reference, std::span<const float> recording,
                            std::size_t max_lag_frames, double sample_rate_hz) {
  DelayEstimate est;
  if (reference.empty() || recording.size() < reference.size()) return est;
  const std::size_t last_lag = std::min(max_lag_frames, recording.size() - reference.size());
  double ref_energy = 0.0;
  for (float v : reference) ref_energy += static_cast<double>(v) * v;
  if (ref_energy <= 0.0) return est;

  // Running energy of the recording window, for the normalisation.
  double win_energy = 0.0;
  for (std::size_t i = 0; i < reference.size(); ++i)
    win_energy += static_cast<double>(recording[i]) * recording[i];
  std::vector<double> corr(last_lag + 1, 0.0);
  for (std::size_t lag = 0; lag <= last_lag; ++lag) {
    if (lag > 0) {
      const double out = recording[lag - 1];
      const double in = recording[lag + reference.size() - 1];
      win_energy = std::max(0.0, win_energy - out * out + in * in);
    }
    double acc = 0.0;
    const float* r = recording.data() + lag;
    for (std::size_t i = 0; i < reference.size(); ++i)
      acc += static_cast<double>(reference[i]) * r[i];
    const double denom = std::sqrt(ref_energy * win_energy);
    corr[lag] = denom > 1e-12 ? acc / denom : 0.0;
  }
  const auto best_it = std::max_element(corr.begin(), corr.end());
  const auto best = static_cast<std::size_t>(best_it - corr.begin());
  est.peak = *best_it;
  est.found = est.peak >= 0.5;
  double offset = 0.0;
  if (best > 0 && best < last_lag) {
    const double a = corr[best - 1], b = corr[best], c = corr[best + 1];
    const double denom = a - 2.0 * b + c;
    if (denom < 0.0) offset = 0.5 * (a - c) / denom;
  }
  est.delay_frames = static_cast<double>(best) + offset;
  const auto guard = static_cast<std::size_t>(0.002 * sample_rate_hz);
  double sidelobe = 1e-9;
  for (std::size_t lag = 0; lag <= last_lag; ++lag)
    if (lag + guard < best || lag > best + guard)
      sidelobe = std::max(sidelobe, std::fabs(corr[lag]));
  est.peak_to_sidelobe = est.peak / sidelobe;
  return est;
}

}  // namespace periscope::audio
