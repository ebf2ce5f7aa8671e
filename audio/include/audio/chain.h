// audio/chain.h — the per-callback processing chain: high-pass, gain, mute, swap, mono, meters.
//
// Threads: process() runs on the audio callback thread only; it never allocates, locks, logs or
// does I/O. The controls (setGainDb, setMute, ...) and meters() may be called from any thread:
// they are relaxed atomics, so a change takes effect at the next callback. Order in the chain:
// high-pass (rumble) -> L/R swap -> mono fold -> gain/mute -> meters (what the ears get).
#pragma once

#include <atomic>
#include <cstddef>

#include "audio/biquad.h"

namespace periscope::audio {

inline constexpr int kChannels = 2;  // interleaved stereo everywhere in this part

struct ChainSettings {
  double sample_rate_hz = 48000.0;
  bool highpass_enabled = true;
  double highpass_cutoff_hz = 100.0;  // robot vibration rumble sits below this
  double gain_db = 0.0;
  bool mute = false;
  bool swap_channels = false;  // left <-> right, for a microphone mounted backwards
  bool mono = false;           // (L + R) / 2 on both ears
};

struct Meters {
  float peak_left_db = -120.0f;  // dBFS of the last callback block, floor -120
  float peak_right_db = -120.0f;
  float rms_left_db = -120.0f;
  float rms_right_db = -120.0f;
};

class ProcessingChain {
 public:
  explicit ProcessingChain(const ChainSettings& s);

  // Audio thread. In place on `frames` interleaved stereo frames.
  void process(float* interleaved, std::size_t frames);

  // Any thread.
  void setGainDb(double gain_db);
  void setMute(bool mute) { mute_.store(mute, std::memory_order_relaxed); }
  void setSwap(bool swap) { swap_.store(swap, std::memory_order_relaxed); }
  void setMono(bool mono) { mono_.store(mono, std::memory_order_relaxed); }
  Meters meters() const;

 private:
  bool highpass_enabled_;
  Biquad hp_left_, hp_right_;
  std::atomic<float> gain_linear_{1.0f};
  std::atomic<bool> mute_{false}, swap_{false}, mono_{false};
  std::atomic<float> peak_left_{0.0f}, peak_right_{0.0f}, rms_left_{0.0f}, rms_right_{0.0f};
};

// Linear amplitude to dBFS with a -120 dB floor (so silence is a number, not -inf).
float amplitudeToDb(float amplitude);

}  // namespace periscope::audio
