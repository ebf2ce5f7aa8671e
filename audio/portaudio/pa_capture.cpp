// audio/portaudio/pa_capture.cpp — the PortAudio backend of CaptureStream: one input stream
// into an SPSC ring, each callback's time kept for the reader's capture times.
#include <atomic>

#include "audio/capture_stream.h"
#include "audio/chain.h"
#include "audio/portaudio/pa_common.h"
#include "audio/portaudio/pa_stream.h"
#include "audio/spsc_ring.h"

namespace periscope::audio {

namespace {

class PaCaptureStream final : public CaptureStream {
 public:
  PaCaptureStream(std::unique_ptr<pa::Session> session, double rate_hz, std::string desc)
      : session_(std::move(session)),
        rate_hz_(rate_hz),
        ring_(static_cast<std::size_t>(rate_hz)),  // a second: the pump is never that late
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex d) {
    const auto in = pa::streamParameters(d, true, c.target_latency_ms);
    auto s = pa::openStream(c, &in, nullptr, &PaCaptureStream::callback, this);
    if (!s) return s.error();
    stream_ = std::move(*s);
    return pa::startStream(stream_.get(), description_);
  }

  double sampleRateHz() const override { return rate_hz_; }

  std::size_t read(float* out, std::size_t max_frames, core::TimestampNs& first_ns) override {
    // The newest frame in the ring came with the latest callback; retry if one lands between
    // reading its time and the fill (seqlock on the callback count).
    for (int attempt = 0; attempt < 4; ++attempt) {
      const std::uint64_t before = counters_.callbacks.load(std::memory_order_acquire);
      const core::TimestampNs last_ns = counters_.last_ns.load(std::memory_order_acquire);
      const std::size_t fill = ring_.fill();
      if (counters_.callbacks.load(std::memory_order_acquire) != before) continue;
      if (fill == 0) return 0;
      first_ns =
          last_ns - static_cast<core::DurationNs>(1e9 * static_cast<double>(fill) / rate_hz_);
      return ring_.read(out, std::min(fill, max_frames));
    }
    return 0;  // the callback is racing us; the next read gets it
  }

  CaptureStatus status() const override {
    CaptureStatus s;
    s.callback_count = counters_.callbacks.load(std::memory_order_relaxed);
    s.last_callback_ns = counters_.last_ns.load(std::memory_order_relaxed);
    s.overrun_count = counters_.overruns.load(std::memory_order_relaxed) +
                      ring_overruns_.load(std::memory_order_relaxed);
    s.description = description_;
    return s;
  }
  bool active() const override { return stream_ && Pa_IsStreamActive(stream_.get()) == 1; }
  ~PaCaptureStream() override { stream_.reset(); }

 private:
  static int callback(const void* in, void*, unsigned long frames, const PaStreamCallbackTimeInfo*,
                      PaStreamCallbackFlags flags, void* user) {
    auto* self = static_cast<PaCaptureStream*>(user);
    if (in && self->ring_.write(static_cast<const float*>(in), frames) < frames)
      self->ring_overruns_.fetch_add(1, std::memory_order_relaxed);
    self->counters_.note(frames, flags);  // a read racing this is off by one block at most
    return paContinue;
  }

  std::unique_ptr<pa::Session> session_;  // outlives the stream (declared first)
  double rate_hz_;
  SpscFrameRing ring_;
  std::string description_;
  pa::CallbackCounters counters_;
  std::atomic<std::uint64_t> ring_overruns_{0};
  pa::StreamPtr stream_;
};

}  // namespace

core::Result<std::unique_ptr<CaptureStream>> CaptureStream::open(const AudioConfig& c) {
  auto session = pa::Session::open(c.jack_client_name);
  if (!session) return session.error();
  auto api = pa::resolveHostApi(c.host_api);
  if (!api) return api.error();
  auto in = pa::resolveDevice(c.input_device, *api, true, kChannels, "audio.input_device");
  if (!in) return in.error();
  auto s = std::make_unique<PaCaptureStream>(std::move(*session), c.sample_rate_hz,
                                             "input stream on " + pa::describeDevice(*in));
  if (auto st = s->open(c, *in); !st) return st.error();
  return std::unique_ptr<CaptureStream>(std::move(s));
}

}  // namespace periscope::audio
