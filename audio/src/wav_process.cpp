// audio/wav_process.cpp — libsndfile reading and writing around the processing chain.
#include "audio/wav_process.h"

#include <sndfile.h>

#include <memory>
#include <string>
#include <vector>

namespace periscope::audio {

namespace {
struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};
using SndfilePtr = std::unique_ptr<SNDFILE, SndfileCloser>;

core::Result<SndfilePtr> openForWrite(const std::filesystem::path& out, double rate) {
  SF_INFO info{};
  info.samplerate = static_cast<int>(rate);
  info.channels = kChannels;
  info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
  SNDFILE* f = sf_open(out.c_str(), SFM_WRITE, &info);
  if (!f) return core::Error{"cannot write WAV " + out.string() + ": " + sf_strerror(nullptr)};
  return SndfilePtr(f);
}
}  // namespace

core::Result<WavProcessReport> processWavFile(const std::filesystem::path& in,
                                              const std::filesystem::path& out,
                                              ChainSettings settings, std::size_t block_frames) {
  SF_INFO info{};
  SndfilePtr src(sf_open(in.c_str(), SFM_READ, &info));
  if (!src) return core::Error{"cannot read WAV " + in.string() + ": " + sf_strerror(nullptr)};
  if (info.channels < 1 || info.channels > 2)
    return core::Error{in.string() + ": " + std::to_string(info.channels) +
                       " channels; the chain takes mono or stereo"};
  settings.sample_rate_hz = info.samplerate;
  if (settings.highpass_enabled && settings.highpass_cutoff_hz >= info.samplerate / 2.0)
    return core::Error{in.string() + ": high-pass cutoff " +
                       std::to_string(settings.highpass_cutoff_hz) +
                       " Hz is not below half the file's sample rate"};
  auto dst = openForWrite(out, info.samplerate);
  if (!dst) return dst.error();

  ProcessingChain chain(settings);
  std::vector<float> raw(block_frames * static_cast<std::size_t>(info.channels));
  std::vector<float> stereo(block_frames * kChannels);
  WavProcessReport report;
  report.sample_rate_hz = info.samplerate;
  for (;;) {
    const sf_count_t got =
        sf_readf_float(src.get(), raw.data(), static_cast<sf_count_t>(block_frames));
    if (got <= 0) break;
    const auto n = static_cast<std::size_t>(got);
    for (std::size_t i = 0; i < n; ++i) {
      stereo[2 * i] = raw[i * info.channels];
      stereo[2 * i + 1] = raw[i * info.channels + (info.channels - 1)];
    }
    chain.process(stereo.data(), n);
    if (sf_writef_float(dst->get(), stereo.data(), got) != got)
      return core::Error{"writing " + out.string() + " failed: " + sf_strerror(dst->get())};
    report.frames += n;
  }
  report.final_meters = chain.meters();
  return report;
}

core::Status writeStereoWav(const std::filesystem::path& out, const float* interleaved,
                            std::size_t frames, double sample_rate_hz) {
  auto dst = openForWrite(out, sample_rate_hz);
  if (!dst) return dst.error();
  const auto n = static_cast<sf_count_t>(frames);
  if (sf_writef_float(dst->get(), interleaved, n) != n)
    return core::Error{"writing " + out.string() + " failed: " + sf_strerror(dst->get())};
  return {};
}

}  // namespace periscope::audio
