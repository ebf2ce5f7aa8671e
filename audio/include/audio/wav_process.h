// audio/wav_process.h — offline mode: WAV in -> the same ProcessingChain -> WAV out (libsndfile).
//
// For tests and tuning without a device. The chain runs in blocks of `block_frames`, as in a
// callback. A mono input is duplicated to both channels; more than two channels is an error.
// The output is 32-bit float WAV at the input's sample rate (the chain is designed for it).
#pragma once

#include <cstddef>
#include <filesystem>

#include "audio/chain.h"
#include "core/result.h"

namespace periscope::audio {

struct WavProcessReport {
  std::size_t frames = 0;
  double sample_rate_hz = 0.0;
  Meters final_meters;
};

// `settings.sample_rate_hz` is replaced by the file's rate.
core::Result<WavProcessReport> processWavFile(const std::filesystem::path& in,
                                              const std::filesystem::path& out,
                                              ChainSettings settings,
                                              std::size_t block_frames = 256);

// Writes interleaved stereo float frames to a 32-bit float WAV (test signals, recordings).
core::Status writeStereoWav(const std::filesystem::path& out, const float* interleaved,
                            std::size_t frames, double sample_rate_hz);

}  // namespace periscope::audio
