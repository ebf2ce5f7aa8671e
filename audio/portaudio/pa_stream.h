// audio/portaudio/pa_stream.h — opening, starting and counting PortAudio streams: the pieces the
// passthroughs (local and network input) and the capture stream share (internal header).
#pragma once

#include <portaudio.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "audio/audio_config.h"
#include "core/clock.h"
#include "core/result.h"

namespace periscope::audio::pa {

inline constexpr std::size_t kMaxBlockFrames = 4096;  // callbacks larger than this are chunked

// Counters every callback updates (relaxed atomics; read by status()).
struct CallbackCounters {
  std::atomic<std::uint64_t> callbacks{0};
  std::atomic<core::TimestampNs> last_ns{0};
  std::atomic<std::uint64_t> frames{0};
  std::atomic<std::uint64_t> input_frames{0};
  std::atomic<std::uint64_t> underruns{0};
  std::atomic<std::uint64_t> overruns{0};

  void note(unsigned long n, PaStreamCallbackFlags flags) {
    if (flags & (paOutputUnderflow | paInputUnderflow))
      underruns.fetch_add(1, std::memory_order_relaxed);
    if (flags & (paInputOverflow | paOutputOverflow))
      overruns.fetch_add(1, std::memory_order_relaxed);
    frames.store(n, std::memory_order_relaxed);
    last_ns.store(core::Clock::nowNs(), std::memory_order_relaxed);
    callbacks.fetch_add(1, std::memory_order_relaxed);
  }
};

struct StreamCloser {
  void operator()(PaStream* s) const {
    Pa_AbortStream(s);
    Pa_CloseStream(s);
  }
};
using StreamPtr = std::unique_ptr<PaStream, StreamCloser>;

// Stereo float32 on device `d`; suggested_ms > 0: that latency, else the device's low default.
PaStreamParameters streamParameters(PaDeviceIndex d, bool input, double suggested_ms);

// Checks the format (the error names audio.sample_rate_hz and the device), then opens.
core::Result<StreamPtr> openStream(const AudioConfig& c, const PaStreamParameters* in,
                                   const PaStreamParameters* out, PaStreamCallback* cb, void* user);

core::Status startStream(PaStream* s, const std::string& what);

}  // namespace periscope::audio::pa
