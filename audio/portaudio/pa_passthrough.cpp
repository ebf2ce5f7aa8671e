// audio/portaudio/pa_passthrough.cpp — the PortAudio backend of Passthrough: duplex and split.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <thread>

#include "audio/passthrough.h"
#include "audio/portaudio/pa_common.h"
#include "audio/portaudio/pa_stream.h"
#include "audio/src/latency_search.h"

namespace periscope::audio {

namespace {

using pa::CallbackCounters;
using pa::kMaxBlockFrames;
using pa::openStream;
using pa::startStream;
using pa::streamParameters;
using pa::StreamPtr;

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
    const auto in = streamParameters(d, true, suggested_ms);
    const auto out = streamParameters(d, false, suggested_ms);
    auto s = openStream(c, &in, &out, &DuplexPassthrough::callback, this);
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
    const auto in = streamParameters(in_dev, true, suggested_ms);
    const auto out = streamParameters(out_dev, false, suggested_ms);
    auto si = openStream(c, &in, nullptr, &SplitPassthrough::inputCallback, this);
    if (!si) return si.error();
    auto so = openStream(c, nullptr, &out, &SplitPassthrough::outputCallback, this);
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

// One attempt at one suggested latency: a fresh, running passthrough on the resolved devices.
struct PassthroughOpener {
  const AudioConfig& c;
  PaDeviceIndex in = paNoDevice, out = paNoDevice;
  bool split = false;

  core::Result<std::unique_ptr<PaPassthrough>> operator()(double suggested_ms) const {
    auto s = pa::Session::open(c.jack_client_name);  // nested: PortAudio counts them
    if (!s) return s.error();
    if (!split) {
      auto p = std::make_unique<DuplexPassthrough>(std::move(*s), c,
                                                   "duplex stream on " + pa::describeDevice(in));
      if (auto st = p->open(c, in, suggested_ms); !st) return st.error();
      return std::unique_ptr<PaPassthrough>(std::move(p));
    }
    auto bridge = ClockBridge::create(c.bridgeSettings(c.sample_rate_hz, c.sample_rate_hz));
    if (!bridge) return bridge.error();
    auto p = std::make_unique<SplitPassthrough>(
        std::move(*s), c, std::move(*bridge),
        "split streams " + pa::describeDevice(in) + " -> " + pa::describeDevice(out));
    if (auto st = p->open(c, in, out, suggested_ms); !st) return st.error();
    return std::unique_ptr<PaPassthrough>(std::move(p));
  }
};

bool isJack(PaDeviceIndex d) {
  return Pa_GetHostApiInfo(Pa_GetDeviceInfo(d)->hostApi)->type == paJACK;
}

// Host APIs that size their buffers from the suggested latency: re-open per candidate, keep the
// lowest that runs clean. Returns the running passthrough at the chosen latency.
core::Result<std::unique_ptr<PaPassthrough>> probeDeviceLatency(const PassthroughOpener& openAt,
                                                                core::TimestampNs probe_start,
                                                                LatencyChoice& choice,
                                                                std::string& summary) {
  const AudioConfig& c = openAt.c;
  const PaDeviceInfo* oi = Pa_GetDeviceInfo(openAt.out);
  const PaDeviceInfo* ii = Pa_GetDeviceInfo(openAt.in);
  const double low_ms = 1e3 * std::max(oi->defaultLowOutputLatency, ii->defaultLowInputLatency);
  const double high_ms =
      std::max(1e3 * std::max(oi->defaultHighOutputLatency, ii->defaultHighInputLatency), low_ms);
  const std::vector<double> ladder = deviceLadderMs(low_ms, high_ms);
  std::unique_ptr<PaPassthrough> p;
  std::optional<core::Error> open_error;
  const LatencySearchResult r =
      searchLowestClean(ladder, trialsLeft(c, probe_start), [&](double ms) {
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
  summary = "device " + r.summary;
  return p;
}

// The configured latency (or, on JACK, the server's period: nothing to probe).
core::Result<std::unique_ptr<PaPassthrough>> openAtConfiguredLatency(
    const PassthroughOpener& openAt, bool jack, LatencyChoice& choice, std::string& summary) {
  const AudioConfig& c = openAt.c;
  auto q = openAt(c.target_latency_ms);
  if (!q) return q.error();
  std::unique_ptr<PaPassthrough> p = std::move(*q);
  warmUp(*p);
  const PassthroughStatus st = p->status();
  if (jack) {
    choice.device_latency_ms = 1e3 * static_cast<double>(st.frames_per_callback) / c.sample_rate_hz;
    summary = "JACK period " + std::to_string(st.frames_per_callback) + " frames (the server's)";
  } else {
    const PaDeviceInfo* oi = Pa_GetDeviceInfo(openAt.out);
    choice.device_latency_ms =
        c.target_latency_ms > 0 ? c.target_latency_ms : 1e3 * oi->defaultLowOutputLatency;
    summary = "device " + formatMs(choice.device_latency_ms) + " (configured)";
  }
  return p;
}

// Split streams: the bridge target, probed on the running streams (auto) or the configured one
// stepped up to its floor. Returns what was chosen, for the summary.
std::string chooseBridgeTarget(const AudioConfig& c, PaPassthrough& p,
                               core::TimestampNs probe_start, LatencyChoice& choice) {
  const PassthroughStatus st = p.status();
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
        [&](double ms) { return bridgeTrial(p, ms, c.sample_rate_hz, c.probe_window_ms); });
    p.bridge()->setTargetFillFrames(
        static_cast<std::size_t>(std::lround(ladder[r.chosen] * 1e-3 * c.sample_rate_hz)));
    choice.clean = choice.clean && r.clean;
    return "bridge " + r.summary;
  }
  if (c.bridge_target_ms < floor_ms) {
    p.bridge()->setTargetFillFrames(static_cast<std::size_t>(std::ceil(floor_frames)));
    choice.stepped_up = true;
    return "bridge audio.bridge_target_ms = " + formatMs(c.bridge_target_ms) +
           " is below one input plus one output block (" +
           std::to_string(st.input_frames_per_callback) + " + " +
           std::to_string(st.frames_per_callback) + " frames); stepped up to " + formatMs(floor_ms);
  }
  return "bridge " + formatMs(c.bridge_target_ms) + " (configured)";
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

  const PassthroughOpener openAt{c, *in, *out, split};
  const core::TimestampNs probe_start = core::Clock::nowNs();
  const bool jack = isJack(*in) || isJack(*out);
  LatencyChoice choice;
  choice.device_auto = c.target_latency_ms <= 0;
  choice.bridge_auto = split && c.bridge_target_ms <= 0;
  std::string device_summary, bridge_summary;
  auto opened = choice.device_auto && !jack
                    ? probeDeviceLatency(openAt, probe_start, choice, device_summary)
                    : openAtConfiguredLatency(openAt, jack, choice, device_summary);
  if (!opened) return opened.error();
  std::unique_ptr<PaPassthrough> p = std::move(*opened);
  if (split) bridge_summary = chooseBridgeTarget(c, *p, probe_start, choice);
  choice.probe_ms = static_cast<double>(msSince(probe_start));
  choice.summary = device_summary + (bridge_summary.empty() ? "" : "; " + bridge_summary);
  if (!choice.clean) choice.summary += "; nothing ran clean, using the highest";
  p->setLatencyChoice(std::move(choice));
  return std::unique_ptr<Passthrough>(std::move(p));
}

}  // namespace periscope::audio
