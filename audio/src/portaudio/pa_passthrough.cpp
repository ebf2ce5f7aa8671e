// audio/src/portaudio/pa_passthrough.cpp — the PortAudio backend of Passthrough: duplex and split.
#include <algorithm>
#include <atomic>
#include <cstring>

#include "audio/passthrough.h"
#include "pa_common.h"

namespace periscope::audio {

namespace {

constexpr std::size_t kMaxBlockFrames = 4096;  // callbacks larger than this are chunked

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

core::Result<PaStreamParameters> streamParameters(const AudioConfig& c, PaDeviceIndex d,
                                                  bool input) {
  const PaDeviceInfo* info = Pa_GetDeviceInfo(d);
  PaStreamParameters p{};
  p.device = d;
  p.channelCount = kChannels;
  p.sampleFormat = paFloat32;
  p.suggestedLatency = c.target_latency_ms > 0
                           ? c.target_latency_ms / 1e3
                           : (input ? info->defaultLowInputLatency : info->defaultLowOutputLatency);
  p.hostApiSpecificStreamInfo = nullptr;
  return p;
}

core::Result<StreamPtr> openStream(const AudioConfig& c, const PaStreamParameters* in,
                                   const PaStreamParameters* out, PaStreamCallback* cb,
                                   void* user) {
  const PaError supported = Pa_IsFormatSupported(in, out, c.sample_rate_hz);
  if (supported != paFormatIsSupported) {
    const PaDeviceIndex d = in ? in->device : out->device;
    return core::Error{"audio.sample_rate_hz = " + std::to_string(c.sample_rate_hz) +
                       ": stereo float32 is not supported by " + pa::describeDevice(d) + ": " +
                       pa::paError(supported)};
  }
  PaStream* s = nullptr;
  const unsigned long fpb = c.frames_per_buffer > 0
                                ? static_cast<unsigned long>(c.frames_per_buffer)
                                : paFramesPerBufferUnspecified;
  const PaError e = Pa_OpenStream(&s, in, out, c.sample_rate_hz, fpb, paNoFlag, cb, user);
  if (e != paNoError)
    return core::Error{"cannot open audio stream on " +
                       pa::describeDevice(in ? in->device : out->device) + ": " + pa::paError(e)};
  return StreamPtr(s);
}

core::Status startStream(PaStream* s, const std::string& what) {
  const PaError e = Pa_StartStream(s);
  if (e != paNoError) return core::Error{"cannot start " + what + ": " + pa::paError(e)};
  return {};
}

class DuplexPassthrough final : public Passthrough {
 public:
  DuplexPassthrough(std::unique_ptr<pa::Session> session, const AudioConfig& c, std::string desc)
      : session_(std::move(session)),
        chain_(c.chainSettings()),
        rate_hz_(c.sample_rate_hz),
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex d) {
    auto in = streamParameters(c, d, true);
    auto out = streamParameters(c, d, false);
    auto s = openStream(c, &*in, &*out, &DuplexPassthrough::callback, this);
    if (!s) return s.error();
    stream_ = std::move(*s);
    return startStream(stream_.get(), "duplex stream on " + pa::describeDevice(d));
  }

  PassthroughStatus status() const override {
    PassthroughStatus st;
    st.description = description_;
    st.callback_count = counters_.callbacks.load(std::memory_order_relaxed);
    st.last_callback_ns = counters_.last_ns.load(std::memory_order_relaxed);
    st.frames_per_callback = counters_.frames.load(std::memory_order_relaxed);
    st.underrun_count = counters_.underruns.load(std::memory_order_relaxed);
    st.overrun_count = counters_.overruns.load(std::memory_order_relaxed);
    st.buffering_latency_ms = 2e3 * static_cast<double>(st.frames_per_callback) / rate_hz_;
    st.meters = chain_.meters();
    return st;
  }
  bool active() const override { return stream_ && Pa_IsStreamActive(stream_.get()) == 1; }
  ProcessingChain& chain() override { return chain_; }
  ~DuplexPassthrough() override { stream_.reset(); }

 private:
  static int callback(const void* in, void* out, unsigned long frames,
                      const PaStreamCallbackTimeInfo*, PaStreamCallbackFlags flags, void* user) {
    auto* self = static_cast<DuplexPassthrough*>(user);
    auto* o = static_cast<float*>(out);
    if (in)
      std::memcpy(o, in, frames * kChannels * sizeof(float));
    else
      std::memset(o, 0, frames * kChannels * sizeof(float));
    self->chain_.process(o, frames);
    self->counters_.note(frames, flags);
    return paContinue;
  }

  std::unique_ptr<pa::Session> session_;  // outlives the stream (declared first)
  ProcessingChain chain_;
  double rate_hz_;
  std::string description_;
  CallbackCounters counters_;
  StreamPtr stream_;
};

class SplitPassthrough final : public Passthrough {
 public:
  SplitPassthrough(std::unique_ptr<pa::Session> session, const AudioConfig& c,
                   std::unique_ptr<ClockBridge> bridge, std::string desc)
      : session_(std::move(session)),
        chain_(c.chainSettings()),
        bridge_(std::move(bridge)),
        scratch_(std::make_unique<float[]>(kMaxBlockFrames * kChannels)),
        rate_hz_(c.sample_rate_hz),
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex in_dev, PaDeviceIndex out_dev) {
    auto in = streamParameters(c, in_dev, true);
    auto out = streamParameters(c, out_dev, false);
    auto si = openStream(c, &*in, nullptr, &SplitPassthrough::inputCallback, this);
    if (!si) return si.error();
    auto so = openStream(c, nullptr, &*out, &SplitPassthrough::outputCallback, this);
    if (!so) return so.error();
    input_ = std::move(*si);
    output_ = std::move(*so);
    if (auto st = startStream(output_.get(), "output stream on " + pa::describeDevice(out_dev));
        !st)
      return st;
    return startStream(input_.get(), "input stream on " + pa::describeDevice(in_dev));
  }

  PassthroughStatus status() const override {
    PassthroughStatus st;
    st.split = true;
    st.description = description_;
    const ClockBridgeStatus b = bridge_->status();
    st.callback_count = out_counters_.callbacks.load(std::memory_order_relaxed);
    st.last_callback_ns = std::min(out_counters_.last_ns.load(std::memory_order_relaxed),
                                   in_counters_.last_ns.load(std::memory_order_relaxed));
    st.frames_per_callback = out_counters_.frames.load(std::memory_order_relaxed);
    st.underrun_count = out_counters_.underruns.load(std::memory_order_relaxed) + b.underrun_count;
    st.overrun_count = in_counters_.overruns.load(std::memory_order_relaxed) + b.overrun_count;
    st.fill_frames = b.fill_frames;
    st.ratio = b.ratio;
    const double in_frames =
        static_cast<double>(in_counters_.frames.load(std::memory_order_relaxed));
    st.buffering_latency_ms =
        1e3 * (in_frames + static_cast<double>(st.frames_per_callback) + b.fill_frames) / rate_hz_;
    st.meters = chain_.meters();
    return st;
  }
  bool active() const override {
    return input_ && output_ && Pa_IsStreamActive(input_.get()) == 1 &&
           Pa_IsStreamActive(output_.get()) == 1;
  }
  ProcessingChain& chain() override { return chain_; }
  ~SplitPassthrough() override {
    input_.reset();
    output_.reset();
  }

 private:
  static int inputCallback(const void* in, void*, unsigned long frames,
                           const PaStreamCallbackTimeInfo*, PaStreamCallbackFlags flags,
                           void* user) {
    auto* self = static_cast<SplitPassthrough*>(user);
    const core::TimestampNs now = core::Clock::nowNs();
    const auto* src = static_cast<const float*>(in);
    for (unsigned long done = 0; done < frames;) {
      const std::size_t n = std::min<std::size_t>(frames - done, kMaxBlockFrames);
      float* block = self->scratch_.get();
      if (src)
        std::memcpy(block, src + done * kChannels, n * kChannels * sizeof(float));
      else
        std::memset(block, 0, n * kChannels * sizeof(float));
      self->chain_.process(block, n);
      self->bridge_->push(block, n, now);
      done += n;
    }
    self->in_counters_.note(frames, flags);
    return paContinue;
  }
  static int outputCallback(const void*, void* out, unsigned long frames,
                            const PaStreamCallbackTimeInfo*, PaStreamCallbackFlags flags,
                            void* user) {
    auto* self = static_cast<SplitPassthrough*>(user);
    const core::TimestampNs now = core::Clock::nowNs();
    auto* o = static_cast<float*>(out);
    for (unsigned long done = 0; done < frames;) {
      const std::size_t n = std::min<std::size_t>(frames - done, kMaxBlockFrames);
      self->bridge_->pull(o + done * kChannels, n, now);
      done += n;
    }
    self->out_counters_.note(frames, flags);
    return paContinue;
  }

  std::unique_ptr<pa::Session> session_;
  ProcessingChain chain_;
  std::unique_ptr<ClockBridge> bridge_;
  std::unique_ptr<float[]> scratch_;  // input callback's processing buffer
  double rate_hz_;
  std::string description_;
  CallbackCounters in_counters_, out_counters_;
  StreamPtr input_, output_;
};

}  // namespace

core::Result<std::unique_ptr<Passthrough>> openPassthrough(const AudioConfig& c) {
  if (c.highpass_enabled && c.highpass_cutoff_hz >= c.sample_rate_hz / 2)
    return core::Error{"audio.highpass_cutoff_hz = " + std::to_string(c.highpass_cutoff_hz) +
                       ": must be below half of audio.sample_rate_hz"};
  auto devices = pa::openConfiguredDevices(c, kChannels);
  if (!devices) return devices.error();
  const PaDeviceIndex in = devices->input, out = devices->output;
  const bool split = c.mode == "split" || (c.mode == "auto" && in != out);
  if (!split && in != out)
    return core::Error{
        "audio.mode = \"duplex\" needs one device for input and output, but "
        "audio.input_device is " +
        pa::describeDevice(in) + " and audio.output_device is " + pa::describeDevice(out)};
  if (!split) {
    auto p = std::make_unique<DuplexPassthrough>(std::move(devices->session), c,
                                                 "duplex stream on " + pa::describeDevice(in));
    if (auto st = p->open(c, in); !st) return st.error();
    return std::unique_ptr<Passthrough>(std::move(p));
  }
  auto bridge = ClockBridge::create(c.bridgeSettings(c.sample_rate_hz, c.sample_rate_hz));
  if (!bridge) return bridge.error();
  auto p = std::make_unique<SplitPassthrough>(
      std::move(devices->session), c, std::move(*bridge),
      "split streams " + pa::describeDevice(in) + " -> " + pa::describeDevice(out));
  if (auto st = p->open(c, in, out); !st) return st.error();
  return std::unique_ptr<Passthrough>(std::move(p));
}

}  // namespace periscope::audio
