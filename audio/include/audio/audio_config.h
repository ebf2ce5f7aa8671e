// audio/audio_config.h — the [audio] section: devices, buffering, drift loop, processing chain.
//
// Validated once by the binder (ranges, choices); openPassthrough() then checks what only the
// devices can answer (does the name match, is the rate supported) and says which key was wrong.
#pragma once

#include <cstdint>
#include <string>

#include "audio/chain.h"
#include "audio/clock_bridge.h"
#include "core/config.h"

namespace periscope::audio {

inline constexpr double kAutoBridgeMaxMs = 20.0;  // top of the auto bridge-target ladder

// Where the microphone's samples come from (audio.input).
enum class AudioInput { kDevice, kNetwork };
inline constexpr core::EnumNames<AudioInput, 2> kAudioInputNames{
    {{"device", AudioInput::kDevice}, {"network", AudioInput::kNetwork}}};
// PortAudio host API (audio.host_api): default lists every host API.
enum class HostApi { kDefault, kAlsa, kJack };
inline constexpr core::EnumNames<HostApi, 3> kHostApiNames{
    {{"default", HostApi::kDefault}, {"alsa", HostApi::kAlsa}, {"jack", HostApi::kJack}}};
// One full-duplex stream, or two streams bridged by a resampler; auto: duplex iff input and
// output are the same device.
enum class StreamMode { kAuto, kDuplex, kSplit };
inline constexpr core::EnumNames<StreamMode, 3> kStreamModeNames{
    {{"auto", StreamMode::kAuto}, {"duplex", StreamMode::kDuplex}, {"split", StreamMode::kSplit}}};
inline constexpr core::EnumNames<ResamplerQuality, 4> kResamplerNames{
    {{"sinc_fastest", ResamplerQuality::kSincFastest},
     {"sinc_medium", ResamplerQuality::kSincMedium},
     {"sinc_best", ResamplerQuality::kSincBest},
     {"linear", ResamplerQuality::kLinear}}};

struct AudioConfig {
  bool enabled = true;
  // device: audio.input_device (a microphone on this PC); network: the robot node's stream
  // (docs/network.md), into the same bridge, with audio.output_device's clock ruling.
  AudioInput input = AudioInput::kDevice;
  HostApi host_api = HostApi::kDefault;
  std::string input_device;  // "" default device; a number: index; else name substring
  std::string output_device;
  StreamMode mode = StreamMode::kAuto;
  double sample_rate_hz = 48000.0;
  int frames_per_buffer = 0;  // 0: paFramesPerBufferUnspecified (JACK's period)
  // 0 (auto): the lowest suggested latency that runs without xruns, probed at open (JACK: the
  // server's period, nothing to probe). See audio/src/latency_search.h.
  double target_latency_ms = 0.0;
  std::string jack_client_name = "periscope";

  // Split streams (two clocks): ring + adaptive resampler.
  // Ring fill the drift loop holds. 0 (auto): the lowest that runs without underruns, probed at
  // open up to kAutoBridgeMaxMs. A value below one input plus one output block is stepped up.
  double bridge_target_ms = 0.0;
  double bridge_resync_ms = 20.0;  // fill error beyond this: hard resync
  ResamplerQuality resampler = ResamplerQuality::kSincFastest;
  double wide_bandwidth_hz = 1.0;     // drift loop while locking
  double narrow_bandwidth_hz = 0.05;  // drift loop once locked
  double lock_time_s = 4.0;
  double max_ratio_correction = 0.05;

  // Processing chain.
  bool highpass_enabled = true;
  double highpass_cutoff_hz = 100.0;
  double gain_db = 0.0;
  bool mute = false;
  bool swap_channels = false;
  bool mono = false;

  // The auto probe: each candidate runs this long (after a short warm-up); all of them together
  // at most probe_budget_ms.
  int probe_window_ms = 400;
  int probe_budget_ms = 5000;

  int retry_period_ms = 2000;  // a missing or vanished device is retried this often
  int status_period_ms = 250;  // audio.csv rows

  ChainSettings chainSettings() const;
  // Bridge settings for an input at `input_rate_hz` feeding an output at `output_rate_hz`.
  ClockBridgeSettings bridgeSettings(double input_rate_hz, double output_rate_hz) const;
};

void bindAudioConfig(core::ConfigBinder& b, AudioConfig& c);
// Cross-field rules of [audio]: a JACK client name when JACK may be used, one probe window
// within the probe budget, the drift loop narrower once locked than while locking.
void validate(const AudioConfig& c, core::ConfigErrors& errors);

}  // namespace periscope::audio
