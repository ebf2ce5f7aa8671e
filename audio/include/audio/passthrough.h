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
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "audio/audio_config.h"
#include "audio/chain.h"
#include "audio/clock_bridge.h"
#include "core/clock.h"
#include "core/result.h"

namespace periscope::audio {

struct PassthroughStatus {
  bool split = false;
  std::uint64_t callback_count = 0;        // output (or duplex) callbacks so far
  core::TimestampNs last_callback_ns = 0;  // core::Clock time of the latest one
  std::uint64_t frames_per_callback = 0;   // the latest callback's block
  std::uint64_t underrun_count = 0;        // PortAudio output underflows + bridge underruns
  std::uint64_t overrun_count = 0;         // PortAudio input overflows + bridge overruns
  double fill_frames = 0.0;                // split only: bridge fill estimate
  double ratio = 1.0;                      // split only: resampling ratio (1 = nominal)
  // Software path latency from the block sizes actually seen (in + out blocks, plus the bridge
  // fill when split) — an estimate; `periscope audio --measure-latency` measures the real one.
  double buffering_latency_ms = 0.0;
  Meters meters;
  std::string description;  // "duplex on 'system' (JACK ...)" etc.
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

}  // namespace periscope::audio
