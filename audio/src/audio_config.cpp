// audio/audio_config.cpp — binds [audio] keys with ranges and docs; derives chain/bridge settings.
#include "audio/audio_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace periscope::audio {

ChainSettings AudioConfig::chainSettings() const {
  ChainSettings s;
  s.sample_rate_hz = sample_rate_hz;
  s.highpass_enabled = highpass_enabled;
  s.highpass_cutoff_hz = highpass_cutoff_hz;
  s.gain_db = gain_db;
  s.mute = mute;
  s.swap_channels = swap_channels;
  s.mono = mono;
  return s;
}

ClockBridgeSettings AudioConfig::bridgeSettings(double input_rate_hz, double output_rate_hz) const {
  ClockBridgeSettings s;
  s.input_rate_hz = input_rate_hz;
  s.output_rate_hz = output_rate_hz;
  s.target_fill_frames =
      // Auto starts at the top of its ladder (safe while the device latency is probed); the
      // probe then steps it down. The ring is sized for the top either way.
      static_cast<std::size_t>(std::lround(
          (bridge_target_ms > 0 ? bridge_target_ms : kAutoBridgeMaxMs) * 1e-3 * input_rate_hz));
  s.resync_error_frames = bridge_resync_ms * 1e-3 * input_rate_hz;
  std::size_t cap = 1024;
  const auto top_frames = static_cast<std::size_t>(
      std::lround(std::max(bridge_target_ms, kAutoBridgeMaxMs) * 1e-3 * input_rate_hz));
  while (cap < 4 * (top_frames + static_cast<std::size_t>(s.resync_error_frames))) cap <<= 1;
  s.capacity_frames = cap;
  s.quality = resampler;
  s.controller.input_rate_hz = input_rate_hz;
  s.controller.wide_bandwidth_hz = wide_bandwidth_hz;
  s.controller.narrow_bandwidth_hz = narrow_bandwidth_hz;
  s.controller.lock_time_s = lock_time_s;
  s.controller.max_correction = max_ratio_correction;
  return s;
}

void bindAudioConfig(core::ConfigBinder& b, AudioConfig& c) {
  b.value("enabled", c.enabled, "Pass the robot's stereo microphone through to the headset");
  b.choice("input", c.input, kAudioInputNames,
           "device: audio.input_device on this PC; network: the robot node's stream "
           "(`periscope robot-node`, network.audio_codec) into the same drift-locked bridge");
  b.choice("host_api", c.host_api, kHostApiNames,
           "PortAudio host API (`periscope audio --list` shows the devices of each)");
  b.value("input_device", c.input_device,
          "Microphone: empty for the default, a device index, or a substring of its name");
  b.value("output_device", c.output_device,
          "Headset output: empty for the default, a device index, or a substring of its name");
  b.choice("mode", c.mode, kStreamModeNames,
           "auto: one full-duplex stream when input and output are the same device, else two "
           "streams with drift-compensating resampling");
  b.value("sample_rate_hz", c.sample_rate_hz, {8000.0, 192000.0}, "Stream sample rate (Hz)");
  b.value("frames_per_buffer", c.frames_per_buffer, {0, 4096},
          "Frames per callback; 0 lets the host choose (JACK: its period)");
  b.value("target_latency_ms", c.target_latency_ms, {0.0, 500.0},
          "Suggested device latency (ms); 0: auto, the lowest that runs without underruns "
          "(probed at start; on JACK the server's period)");
  b.value("jack_client_name", c.jack_client_name, "JACK client name PortAudio registers");
  b.value("bridge_target_ms", c.bridge_target_ms, {0.0, 200.0},
          "Split streams: ring-buffer fill the drift loop holds (ms of input); 0: auto, the "
          "lowest that runs without underruns (probed at start, at most 20 ms); a value below "
          "one input plus one output block is stepped up to that");
  b.value("bridge_resync_ms", c.bridge_resync_ms, {1.0, 1000.0},
          "Split streams: fill error beyond which the ring is re-centred at once (ms)");
  b.choice("resampler", c.resampler, kResamplerNames,
           "libsamplerate converter for drift compensation");
  b.value("wide_bandwidth_hz", c.wide_bandwidth_hz, {0.01, 10.0},
          "Drift loop bandwidth while locking (Hz)");
  b.value("narrow_bandwidth_hz", c.narrow_bandwidth_hz, {0.001, 1.0},
          "Drift loop bandwidth once locked (Hz)");
  b.value("lock_time_s", c.lock_time_s, {0.1, 60.0}, "Seconds at wide bandwidth after a (re)sync");
  b.value("max_ratio_correction", c.max_ratio_correction, {0.0001, 0.1},
          "Largest relative resampling correction (0.05 = +-5 %)");
  b.value("highpass_enabled", c.highpass_enabled, "2nd-order Butterworth high-pass against rumble");
  b.value("highpass_cutoff_hz", c.highpass_cutoff_hz, {10.0, 2000.0}, "High-pass cutoff (Hz)");
  b.value("gain_db", c.gain_db, {-60.0, 40.0}, "Gain (dB)");
  b.value("mute", c.mute, "Silence the output (meters then read the silence)");
  b.value("swap_channels", c.swap_channels, "Swap left and right");
  b.value("mono", c.mono, "Fold to mono, (L + R) / 2 on both ears");
  b.value("probe_window_ms", c.probe_window_ms, {100, 5000},
          "Auto latency: how long each candidate runs before it counts as clean (ms)");
  b.value("probe_budget_ms", c.probe_budget_ms, {200, 60000},
          "Auto latency: the whole probe takes at most about this long (ms)");
  b.value("retry_period_ms", c.retry_period_ms, {100, 60000},
          "A missing or vanished device is retried this often (ms)");
  b.value("status_period_ms", c.status_period_ms, {10, 10000}, "audio.csv row period (ms)");
}

void validate(const AudioConfig& c, core::ConfigErrors& errors) {
  if (!c.enabled) return;
  errors.require(c.host_api == HostApi::kAlsa || !c.jack_client_name.empty(),
                 "audio.jack_client_name", "is empty but audio.host_api may use JACK");
  errors.require(c.probe_window_ms <= c.probe_budget_ms, "audio.probe_window_ms",
                 fmt::format("{} is above audio.probe_budget_ms ({}): no candidate fits",
                             c.probe_window_ms, c.probe_budget_ms));
  errors.require(c.narrow_bandwidth_hz <= c.wide_bandwidth_hz, "audio.narrow_bandwidth_hz",
                 fmt::format("{} is above audio.wide_bandwidth_hz ({})", c.narrow_bandwidth_hz,
                             c.wide_bandwidth_hz));
}

}  // namespace periscope::audio
