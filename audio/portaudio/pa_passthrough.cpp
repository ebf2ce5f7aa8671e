// audio/portaudio/pa_passthrough.cpp — the PortAudio backend of Passthrough: duplex and split.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <thread>

#include "audio/src/latency_search.h"
#include "audio/passthrough.h"
#include "audio/portaudio/pa_common.h"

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

// suggested_ms > 0: that latency; else the device's default low latency.
core::Result<PaStreamParameters> streamParameters(PaDeviceIndex d, bool input,
                                                  double suggested_ms) {
  const PaDeviceInfo* info = Pa_GetDeviceInfo(d);
  PaStreamParameters p{};
  p.device = d;
  p.channelCount = kChannels;
  p.sampleFormat = paFloat32;
  p.suggestedLatency = suggested_ms > 0
                           ? suggested_ms / 1e3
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

// What the probe needs beyond the public interface.
class PaPassthrough : public Passthrough {
 public:
  virtual ClockBridge* bridge() { return nullptr; }
  void setLatencyChoice(LatencyChoice c) { latency_ = std::move(c); }  // before it is shared

 protected:
  LatencyChoice latency_;
};

class DuplexPassthrough final : public PaPassthrough {
 public:
  DuplexPassthrough(std::unique_ptr<pa::Session> session, const AudioConfig& c, std::string desc)
      : session_(std::move(session)),
        chain_(c.chainSettings()),
        rate_hz_(c.sample_rate_hz),
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex d, double suggested_ms) {
    auto in = streamParameters(d, true, suggested_ms);
    auto out = streamParameters(d, false, suggested_ms);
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
    st.input_frames_per_callback = st.frames_per_callback;
    st.buffering_latency_ms = 2e3 * static_cast<double>(st.frames_per_callback) / rate_hz_;
    st.meters = chain_.meters();
    st.latency = latency_;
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

class SplitPassthrough final : public PaPassthrough {
 public:
  SplitPassthrough(std::unique_ptr<pa::Session> session, const AudioConfig& c,
                   std::unique_ptr<ClockBridge> bridge, std::string desc)
      : session_(std::move(session)),
        chain_(c.chainSettings()),
        bridge_(std::move(bridge)),
        scratch_(std::make_unique<float[]>(kMaxBlockFrames * kChannels)),
        rate_hz_(c.sample_rate_hz),
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex in_dev, PaDeviceIndex out_dev,
                    double suggested_ms) {
    auto in = streamParameters(in_dev, true, suggested_ms);
    auto out = streamParameters(out_dev, false, suggested_ms);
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
    st.input_frames_per_callback = in_counters_.frames.load(std::memory_order_relaxed);
    st.buffering_latency_ms = 1e3 *
                              (static_cast<double>(st.input_frames_per_callback) +
                               static_cast<double>(st.frames_per_callback) + b.fill_frames) /
                              rate_hz_;
    st.meters = chain_.meters();
    st.latency = latency_;
    st.latency.bridge_target_ms = 1e3 * static_cast<double>(b.target_fill_frames) / rate_hz_;
    return st;
  }
  bool active() const override {
    return input_ && output_ && Pa_IsStreamActive(input_.get()) == 1 &&
           Pa_IsStreamActive(output_.get()) == 1;
  }
  ProcessingChain& chain() override { return chain_; }
  ClockBridge* bridge() override { return bridge_.get(); }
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

// ---- the auto-latency probe (control thread) ------------------------------------------------

using Ms = std::chrono::milliseconds;

core::TimestampNs msSince(core::TimestampNs t0) {
  return (core::Clock::nowNs() - t0) / 1'000'000;
}

// Waits until both sides have called back a few times (block sizes known) or ~2 s passed, then
// a little longer so start-up xruns (priming, JACK's first cycles) stay out of the window.
void warmUp(const Passthrough& p) {
  const core::TimestampNs t0 = core::Clock::nowNs();
  for (;;) {
    const PassthroughStatus st = p.status();
    if ((st.callback_count >= 8 && st.input_frames_per_callback > 0) || msSince(t0) > 2000) break;
    std::this_thread::sleep_for(Ms(5));
  }
  std::this_thread::sleep_for(Ms(100));
}

// Counts xruns over one window of the running streams.
LatencyTrial measureWindow(const Passthrough& p, int window_ms) {
  const PassthroughStatus a = p.status();
  std::this_thread::sleep_for(Ms(window_ms));
  const PassthroughStatus b = p.status();
  LatencyTrial t;
  t.ran = p.active() && b.callback_count > a.callback_count;
  t.underruns = b.underrun_count - a.underrun_count;
  t.overruns = b.overrun_count - a.overrun_count;
  return t;
}

// Sets the bridge's target and, once it has refilled and plays, counts the bridge's own
// underruns (and resyncs) and overruns over a window. Device xruns (a JACK cycle that ran late
// on a loaded machine) are left out: no bridge target can prevent them, and counting them would
// push the target up for nothing.
LatencyTrial bridgeTrial(PaPassthrough& p, double target_ms, double rate_hz, int window_ms) {
  ClockBridge& bridge = *p.bridge();
  const auto frames = static_cast<std::size_t>(std::lround(target_ms * 1e-3 * rate_hz));
  bridge.setTargetFillFrames(frames);
  const core::TimestampNs t0 = core::Clock::nowNs();
  for (;;) {  // the consumer applies it at its next pull, then refills (or drops) to it
    const ClockBridgeStatus b = bridge.status();
    if (b.target_fill_frames == frames && b.playing) break;
    if (msSince(t0) > 500 + static_cast<core::TimestampNs>(target_ms)) return {};
    std::this_thread::sleep_for(Ms(2));
  }
  std::this_thread::sleep_for(Ms(20));  // the drift loop's first corrections
  const ClockBridgeStatus a = bridge.status();
  const std::uint64_t callbacks = p.status().callback_count;
  std::this_thread::sleep_for(Ms(window_ms));
  const ClockBridgeStatus b = bridge.status();
  LatencyTrial t;
  t.ran = p.active() && p.status().callback_count > callbacks;
  t.underruns = (b.underrun_count - a.underrun_count) + (b.resync_count - a.resync_count);
  t.overruns = b.overrun_count - a.overrun_count;
  return t;
}

std::size_t trialsLeft(const AudioConfig& c, core::TimestampNs probe_start_ns) {
  const double left_ms = static_cast<double>(c.probe_budget_ms - msSince(probe_start_ns));
  return static_cast<std::size_t>(std::max(1.0, left_ms / (c.probe_window_ms + 150.0)));
}

std::string formatMs(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f ms", ms);
  return buf;
}

}  // namespace

core::Result<std::unique_ptr<Passthrough>> openPassthrough(const AudioConfig& c) {
  if (c.highpass_enabled && c.highpass_cutoff_hz >= c.sample_rate_hz / 2)
    return core::Error{"audio.highpass_cutoff_hz = " + std::to_string(c.highpass_cutoff_hz) +
                       ": must be below half of audio.sample_rate_hz"};
  auto session = pa::Session::open(c.jack_client_name);  // held while probing: indices stay valid
  if (!session) return session.error();
  auto api = pa::resolveHostApi(c.host_api);
  if (!api) return api.error();
  auto in = pa::resolveDevice(c.input_device, *api, true, kChannels, "audio.input_device");
  if (!in) return in.error();
  auto out = pa::resolveDevice(c.output_device, *api, false, kChannels, "audio.output_device");
  if (!out) return out.error();
  const bool split = c.mode == StreamMode::kSplit || (c.mode == StreamMode::kAuto && *in != *out);
  if (!split && *in != *out)
    return core::Error{
        "audio.mode = \"duplex\" needs one device for input and output, but "
        "audio.input_device is " +
        pa::describeDevice(*in) + " and audio.output_device is " + pa::describeDevice(*out)};

  // One attempt at one suggested latency: a fresh, running passthrough.
  auto openAt = [&](double suggested_ms) -> core::Result<std::unique_ptr<PaPassthrough>> {
    auto s = pa::Session::open(c.jack_client_name);  // nested: PortAudio counts them
    if (!s) return s.error();
    if (!split) {
      auto p = std::make_unique<DuplexPassthrough>(std::move(*s), c,
                                                   "duplex stream on " + pa::describeDevice(*in));
      if (auto st = p->open(c, *in, suggested_ms); !st) return st.error();
      return std::unique_ptr<PaPassthrough>(std::move(p));
    }
    auto bridge = ClockBridge::create(c.bridgeSettings(c.sample_rate_hz, c.sample_rate_hz));
    if (!bridge) return bridge.error();
    auto p = std::make_unique<SplitPassthrough>(
        std::move(*s), c, std::move(*bridge),
        "split streams " + pa::describeDevice(*in) + " -> " + pa::describeDevice(*out));
    if (auto st = p->open(c, *in, *out, suggested_ms); !st) return st.error();
    return std::unique_ptr<PaPassthrough>(std::move(p));
  };

  const core::TimestampNs probe_start = core::Clock::nowNs();
  const auto isJack = [](PaDeviceIndex d) {
    return Pa_GetHostApiInfo(Pa_GetDeviceInfo(d)->hostApi)->type == paJACK;
  };
  const bool jack = isJack(*in) || isJack(*out);
  LatencyChoice choice;
  choice.device_auto = c.target_latency_ms <= 0;
  choice.bridge_auto = split && c.bridge_target_ms <= 0;
  std::unique_ptr<PaPassthrough> p;
  std::string device_summary, bridge_summary;

  if (choice.device_auto && !jack) {
    // Host APIs that size their buffers from the suggested latency: re-open per candidate.
    const PaDeviceInfo* oi = Pa_GetDeviceInfo(*out);
    const PaDeviceInfo* ii = Pa_GetDeviceInfo(*in);
    const double low_ms = 1e3 * std::max(oi->defaultLowOutputLatency, ii->defaultLowInputLatency);
    const double high_ms =
        std::max(1e3 * std::max(oi->defaultHighOutputLatency, ii->defaultHighInputLatency), low_ms);
    const std::vector<double> ladder = deviceLadderMs(low_ms, high_ms);
    std::optional<core::Error> open_error;
    const std::size_t max_trials = trialsLeft(c, probe_start);
    const LatencySearchResult r = searchLowestClean(ladder, max_trials, [&](double ms) {
      if (open_error) return LatencyTrial{};
      p.reset();
      auto q = openAt(ms);
      if (!q) {
        open_error = q.error();
        return LatencyTrial{};
      }
      p = std::move(*q);
      warmUp(*p);
      return measureWindow(*p, c.probe_window_ms);
    });
    if (open_error) return *open_error;
    if (r.chosen + 1 != r.tried) {  // nothing clean: the highest, which was not tried
      p.reset();
      auto q = openAt(ladder[r.chosen]);
      if (!q) return q.error();
      p = std::move(*q);
      warmUp(*p);
    }
    choice.device_latency_ms = ladder[r.chosen];
    choice.clean = r.clean;
    device_summary = "device " + r.summary;
  } else {
    auto q = openAt(c.target_latency_ms);
    if (!q) return q.error();
    p = std::move(*q);
    warmUp(*p);
    const PassthroughStatus st = p->status();
    if (jack) {
      choice.device_latency_ms =
          1e3 * static_cast<double>(st.frames_per_callback) / c.sample_rate_hz;
      device_summary =
          "JACK period " + std::to_string(st.frames_per_callback) + " frames (the server's)";
    } else {
      const PaDeviceInfo* oi = Pa_GetDeviceInfo(*out);
      choice.device_latency_ms =
          c.target_latency_ms > 0 ? c.target_latency_ms : 1e3 * oi->defaultLowOutputLatency;
      device_summary = "device " + formatMs(choice.device_latency_ms) + " (configured)";
    }
  }

  if (split) {
    const PassthroughStatus st = p->status();
    // The floor, one input block plus one output block: when the two callbacks are not in step,
    // a pull needs a whole output block while up to a whole input block is still being captured.
    const double floor_frames =
        static_cast<double>(st.input_frames_per_callback + st.frames_per_callback);
    const double floor_ms = 1e3 * floor_frames / c.sample_rate_hz;
    if (choice.bridge_auto) {
      const std::vector<double> ladder =
          bridgeLadderMs(floor_frames, c.sample_rate_hz, kAutoBridgeMaxMs);
      const LatencySearchResult r = searchLowestClean(
          ladder, trialsLeft(c, probe_start),
          [&](double ms) { return bridgeTrial(*p, ms, c.sample_rate_hz, c.probe_window_ms); });
      p->bridge()->setTargetFillFrames(
          static_cast<std::size_t>(std::lround(ladder[r.chosen] * 1e-3 * c.sample_rate_hz)));
      choice.clean = choice.clean && r.clean;
      bridge_summary = "bridge " + r.summary;
    } else if (c.bridge_target_ms < floor_ms) {
      p->bridge()->setTargetFillFrames(static_cast<std::size_t>(std::ceil(floor_frames)));
      choice.stepped_up = true;
      bridge_summary = "bridge audio.bridge_target_ms = " + formatMs(c.bridge_target_ms) +
                       " is below one input plus one output block (" +
                       std::to_string(st.input_frames_per_callback) + " + " +
                       std::to_string(st.frames_per_callback) + " frames); stepped up to " +
                       formatMs(floor_ms);
    } else {
      bridge_summary = "bridge " + formatMs(c.bridge_target_ms) + " (configured)";
    }
  }
  choice.probe_ms = static_cast<double>(msSince(probe_start));
  choice.summary = device_summary + (bridge_summary.empty() ? "" : "; " + bridge_summary);
  if (!choice.clean) choice.summary += "; nothing ran clean, using the highest";
  p->setLatencyChoice(std::move(choice));
  return std::unique_ptr<Passthrough>(std::move(p));
}

}  // namespace periscope::audio
