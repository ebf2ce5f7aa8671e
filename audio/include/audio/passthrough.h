// audio/passthrough.h — live microphone -> chain -> headset: one duplex stream or two + bridge.
//
// openPassthrough() resolves the configured devices, opens the stream(s) and starts them; it
// returns a running Passthrough or an error naming the key and the device. The object owns
// PortAudio for its lifetime (destroying it stops and closes the streams). The callbacks never
// allocate, lock, log or do I/O; status() reads their atomics from any thread.
//
// Duplex (same device, or mode = duplex): in -> chain -> out inside one callback.
// Split (different devices, or mode = split): input callback: chain -> ClockBridge::push;
// output callback: ClockBridge::pull, which resamples to track the drift between the clocks.
//
// Auto latency (audio.target_latency_ms = 0 and, split, audio.bridge_target_ms = 0): before it
// returns, openPassthrough() tries candidates from low to high, each for audio.probe_window_ms,
// and keeps the first without underruns or overruns; all of it takes at most about
// audio.probe_budget_ms. Device latencies are tried by re-opening the streams where the host API
// honours them (ALSA); JACK's period is the server's, so there only the bridge target is probed
// (on the running streams), counting the bridge's own underruns, resyncs and overruns. What was
// chosen and why is in PassthroughStatus::latency.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "audio/audio_config.h"
#include "audio/chain.h"
#include "audio/clock_bridge.h"
#include "core/clock.h"
#include "core/result.h"
#include "core/stream_input.h"

namespace periscope::audio {

struct LatencyChoice {
  bool device_auto = false;        // audio.target_latency_ms = 0
  double device_latency_ms = 0.0;  // suggested latency opened with (JACK: the server's period)
  bool bridge_auto = false;        // split and audio.bridge_target_ms = 0
  double bridge_target_ms = 0.0;   // split only: the fill the bridge holds
  bool stepped_up = false;         // a configured bridge_target_ms below the floor was raised
  bool clean = true;      // false: no candidate ran clean, the highest is used (true if not probed)
  double probe_ms = 0.0;  // how long the probe took
  std::string summary;    // what was tried and what each showed
};

struct PassthroughStatus {
  bool split = false;
  std::uint64_t callback_count = 0;             // output (or duplex) callbacks so far
  core::TimestampNs last_callback_ns = 0;       // core::Clock time of the latest one
  std::uint64_t frames_per_callback = 0;        // the latest callback's block
  std::uint64_t input_frames_per_callback = 0;  // split: the input stream's latest block
  std::uint64_t underrun_count = 0;             // PortAudio output underflows + bridge underruns
  std::uint64_t overrun_count = 0;              // PortAudio input overflows + bridge overruns
  double fill_frames = 0.0;                     // split only: bridge fill estimate
  double ratio = 1.0;                           // split only: resampling ratio (1 = nominal)
  // Software path latency from the block sizes actually seen (in + out blocks, plus the bridge
  // fill when split) — an estimate; `periscope audio --measure-latency` measures the real one.
  double buffering_latency_ms = 0.0;
  Meters meters;
  LatencyChoice latency;
  std::string description;                        // "duplex on 'system' (JACK ...)" etc.
  std::optional<core::StreamInputStatus> stream;  // audio.input = "network": the stream's side
};

class Passthrough {
 public:
  virtual ~Passthrough() = default;
  virtual PassthroughStatus status() const = 0;
  // False once PortAudio reports the stream stopped or failed (device unplugged, server gone).
  virtual bool active() const = 0;
  virtual ProcessingChain& chain() = 0;
};

core::Result<std::unique_ptr<Passthrough>> openPassthrough(const AudioConfig& config);

// audio.input = "network": `input` (started here, stopped and destroyed with the passthrough)
// -> chain -> ClockBridge -> an output-only stream on audio.output_device, whose clock rules.
// The bridge holds one input block plus one output block plus the input's jitter frames
// (audio.bridge_target_ms, when set, is a floor); while the input is stalled the bridge plays
// silence and refills once samples return.
core::Result<std::unique_ptr<Passthrough>> openStreamPassthrough(
    const AudioConfig& config, std::unique_ptr<core::StreamInput> input);

}  // namespace periscope::audio
