// audio/chain.cpp — the allocation-free processing chain run inside the audio callback.
#include "audio/chain.h"

#include <algorithm>
#include <cmath>

namespace periscope::audio {

static_assert(std::atomic<float>::is_always_lock_free, "meters must be lock-free atomics");

ProcessingChain::ProcessingChain(const ChainSettings& s)
    : highpass_enabled_(s.highpass_enabled),
      hp_left_(butterworthHighPass(s.highpass_cutoff_hz, s.sample_rate_hz)),
      hp_right_(butterworthHighPass(s.highpass_cutoff_hz, s.sample_rate_hz)) {
  setGainDb(s.gain_db);
  setMute(s.mute);
  setSwap(s.swap_channels);
  setMono(s.mono);
}

void ProcessingChain::setGainDb(double gain_db) {
  gain_linear_.store(static_cast<float>(std::pow(10.0, gain_db / 20.0)), std::memory_order_relaxed);
}

void ProcessingChain::process(float* x, std::size_t frames) {
  const bool swap = swap_.load(std::memory_order_relaxed);
  const bool mono = mono_.load(std::memory_order_relaxed);
  const float gain =
      mute_.load(std::memory_order_relaxed) ? 0.0f : gain_linear_.load(std::memory_order_relaxed);
  float peak_l = 0.0f, peak_r = 0.0f;
  double sum_l = 0.0, sum_r = 0.0;
  for (std::size_t i = 0; i < frames; ++i) {
    float l = x[2 * i];
    float r = x[2 * i + 1];
    if (highpass_enabled_) {
      l = hp_left_.process(l);
      r = hp_right_.process(r);
    }
    if (swap) std::swap(l, r);
    if (mono) l = r = 0.5f * (l + r);
    l *= gain;
    r *= gain;
    x[2 * i] = l;
    x[2 * i + 1] = r;
    peak_l = std::max(peak_l, std::fabs(l));
    peak_r = std::max(peak_r, std::fabs(r));
    sum_l += static_cast<double>(l) * l;
    sum_r += static_cast<double>(r) * r;
  }
  const double n = frames > 0 ? static_cast<double>(frames) : 1.0;
  peak_left_.store(peak_l, std::memory_order_relaxed);
  peak_right_.store(peak_r, std::memory_order_relaxed);
  rms_left_.store(static_cast<float>(std::sqrt(sum_l / n)), std::memory_order_relaxed);
  rms_right_.store(static_cast<float>(std::sqrt(sum_r / n)), std::memory_order_relaxed);
}

Meters ProcessingChain::meters() const {
  return {amplitudeToDb(peak_left_.load(std::memory_order_relaxed)),
          amplitudeToDb(peak_right_.load(std::memory_order_relaxed)),
          amplitudeToDb(rms_left_.load(std::memory_order_relaxed)),
          amplitudeToDb(rms_right_.load(std::memory_order_relaxed))};
}

float amplitudeToDb(float amplitude) {
  return amplitude > 1e-6f ? 20.0f * std::log10(amplitude) : -120.0f;
}

}  // namespace periscope::audio
