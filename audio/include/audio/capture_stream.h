// audio/capture_stream.h — the microphone alone (audio.input_device), for the robot node that
// streams it instead of playing it: an input-only stream into a ring, read by a pump thread
// with each block's capture time in core::Clock.
//
// Threads: read() from one thread (the node's audio pump); status() and active() from any. The
// callback never allocates, locks or logs. Destroying the object stops and closes the stream.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "audio/audio_config.h"
#include "core/clock.h"
#include "core/result.h"

namespace periscope::audio {

struct CaptureStatus {
  std::uint64_t callback_count = 0;
  core::TimestampNs last_callback_ns = 0;
  std::uint64_t overrun_count = 0;  // device overflows + frames the ring could not hold
  std::string description;          // "input stream on 'system' (JACK ...)"
};

class CaptureStream {
 public:
  static core::Result<std::unique_ptr<CaptureStream>> open(const AudioConfig& config);
  virtual ~CaptureStream() = default;
  virtual double sampleRateHz() const = 0;
  // Copies up to max_frames interleaved stereo frames; `first_capture_ns` is when the first of
  // them was captured (core::Clock: the callback that delivered the newest frame, minus the
  // frames after it). Returns 0 when nothing is waiting.
  virtual std::size_t read(float* interleaved, std::size_t max_frames,
                           core::TimestampNs& first_capture_ns) = 0;
  virtual CaptureStatus status() const = 0;
  virtual bool active() const = 0;  // false once PortAudio reports the stream stopped
};

}  // namespace periscope::audio
