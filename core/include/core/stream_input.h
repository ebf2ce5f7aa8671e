// core/stream_input.h — an input that is not a PortAudio device (audio.input = "network"): it
// delivers decoded samples from a thread of its own into the passthrough's drift-locked bridge,
// so the output device's clock rules just as it does for a local microphone. Network's received
// sound implements it and audio's passthrough consumes it; core holds it so neither links the
// other for it.
//
// Threads: start() and stop() from the owner's thread; between them the input calls
// StreamSink::push() from its one delivery thread (the bridge's single producer); status() from
// any thread. Ownership: the passthrough that owns the input owns the sink; the sink outlives
// stop().
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::core {

enum class StreamInputState { kWaiting, kPlaying, kStalled };
const char* streamInputStateName(StreamInputState s);  // "waiting", "playing", "stalled"

struct StreamInputStatus {
  StreamInputState state = StreamInputState::kWaiting;
  std::uint64_t packets_received = 0;
  std::uint64_t packets_lost = 0;         // given up on by the jitter buffer
  std::uint64_t concealed_frames = 0;     // filled by the decoder's concealment or with silence
  std::uint64_t late_dropped_frames = 0;  // arrived too late to be useful (after an outage)
  std::uint64_t foreign_dropped = 0;      // packets from anyone but the configured sender
  std::uint64_t stalls = 0;               // times the stream went quiet
  double network_delay_ms = -1;           // capture -> delivery of the newest block; -1: unknown
  std::string description;                // "network opus from 127.0.0.1:5612"
};

class StreamSink {
 public:
  virtual ~StreamSink() = default;
  // The input's delivery thread. `interleaved` is stereo; `frames` any size; `now_ns` the
  // Clock time of the delivery. The sink may process the samples in place.
  virtual void push(float* interleaved, std::size_t frames, TimestampNs now_ns) = 0;
};

class StreamInput {
 public:
  virtual ~StreamInput() = default;
  virtual double sampleRateHz() const = 0;
  virtual std::size_t blockFrames() const = 0;  // frames per delivery (one packet), typically
  // The frames of arrival jitter the bridge should hold beyond one block (the jitter buffer).
  virtual std::size_t jitterFrames() const = 0;
  virtual Status start(StreamSink& sink) = 0;
  virtual void stop() noexcept = 0;
  virtual StreamInputStatus status() const = 0;
};

// Opens a fresh input each time the supervisor (re)opens the passthrough.
using StreamInputFactory = std::function<Result<std::unique_ptr<StreamInput>>()>;

}  // namespace periscope::core
