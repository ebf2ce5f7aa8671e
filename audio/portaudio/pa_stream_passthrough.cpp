// audio/portaudio/pa_stream_passthrough.cpp — a StreamInput (the network) -> chain -> ClockBridge
// -> one output-only PortAudio stream: the output device's clock rules, as in split mode.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "audio/passthrough.h"
#include "audio/portaudio/pa_common.h"
#include "audio/portaudio/pa_stream.h"

namespace periscope::audio {

namespace {

constexpr double kMaxStreamCorrection = 0.002;  // +-0.2 %: 3.5 cents at most; drift is ~0.01 %

class StreamPassthrough final : public Passthrough, private core::StreamSink {
 public:
  StreamPassthrough(std::unique_ptr<pa::Session> session, const ChainSettings& chain,
                    std::unique_ptr<ClockBridge> bridge, std::unique_ptr<core::StreamInput> input,
                    double output_rate_hz, std::string desc)
      : session_(std::move(session)),
        chain_(chain),
        bridge_(std::move(bridge)),
        input_(std::move(input)),
        input_rate_hz_(input_->sampleRateHz()),
        output_rate_hz_(output_rate_hz),
        description_(std::move(desc)) {}

  core::Status open(const AudioConfig& c, PaDeviceIndex out_dev) {
    const auto out = pa::streamParameters(out_dev, false, c.target_latency_ms);
    auto so = pa::openStream(c, nullptr, &out, &StreamPassthrough::outputCallback, this);
    if (!so) return so.error();
    output_ = std::move(*so);
    if (auto st = pa::startStream(output_.get(), "output stream on " + pa::describeDevice(out_dev));
        !st)
      return st;
    return input_->start(*this);
  }

  PassthroughStatus status() const override {
    PassthroughStatus st;
    st.split = true;
    st.description = description_;
    const ClockBridgeStatus b = bridge_->status();
    st.callback_count = out_counters_.callbacks.load(std::memory_order_relaxed);
    st.last_callback_ns = out_counters_.last_ns.load(std::memory_order_relaxed);
    st.frames_per_callback = out_counters_.frames.load(std::memory_order_relaxed);
    st.input_frames_per_callback = in_block_frames_.load(std::memory_order_relaxed);
    st.underrun_count = out_counters_.underruns.load(std::memory_order_relaxed) + b.underrun_count;
    st.overrun_count = b.overrun_count;
    st.fill_frames = b.fill_frames;
    st.ratio = b.ratio;
    st.buffering_latency_ms =
        1e3 * (static_cast<double>(st.input_frames_per_callback) + b.fill_frames) / input_rate_hz_ +
        1e3 * static_cast<double>(st.frames_per_callback) / output_rate_hz_;
    st.meters = chain_.meters();
    st.latency = latency_;
    st.latency.bridge_target_ms = 1e3 * static_cast<double>(b.target_fill_frames) / input_rate_hz_;
    st.stream = input_->status();
    return st;
  }
  bool active() const override { return output_ && Pa_IsStreamActive(output_.get()) == 1; }
  ProcessingChain& chain() override { return chain_; }
  ClockBridge& bridge() { return *bridge_; }
  void setLatencyChoice(LatencyChoice c) { latency_ = std::move(c); }

  ~StreamPassthrough() override {
    input_->stop();  // no push after this
    output_.reset();
  }

 private:
  // The input's delivery thread (the bridge's one producer).
  void push(float* interleaved, std::size_t frames, core::TimestampNs now_ns) override {
    for (std::size_t done = 0; done < frames;) {
      const std::size_t n = std::min(frames - done, pa::kMaxBlockFrames);
      float* block = interleaved + done * kChannels;
      chain_.process(block, n);
      bridge_->push(block, n, now_ns);
      done += n;
    }
    in_block_frames_.store(frames, std::memory_order_relaxed);
  }

  static int outputCallback(const void*, void* out, unsigned long frames,
                            const PaStreamCallbackTimeInfo*, PaStreamCallbackFlags flags,
                            void* user) {
    auto* self = static_cast<StreamPassthrough*>(user);
    const core::TimestampNs now = core::Clock::nowNs();
    auto* o = static_cast<float*>(out);
    for (unsigned long done = 0; done < frames;) {
      const std::size_t n = std::min<std::size_t>(frames - done, pa::kMaxBlockFrames);
      self->bridge_->pull(o + done * kChannels, n, now);
      done += n;
    }
    self->out_counters_.note(frames, flags);
    return paContinue;
  }

  std::unique_ptr<pa::Session> session_;  // outlives the stream (declared first)
  ProcessingChain chain_;
  std::unique_ptr<ClockBridge> bridge_;
  std::unique_ptr<core::StreamInput> input_;
  double input_rate_hz_, output_rate_hz_;
  std::string description_;
  LatencyChoice latency_;
  pa::CallbackCounters out_counters_;
  std::atomic<std::uint64_t> in_block_frames_{0};
  pa::StreamPtr output_;
};

std::string formatMs(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f ms", ms);
  return buf;
}

}  // namespace

core::Result<std::unique_ptr<Passthrough>> openStreamPassthrough(
    const AudioConfig& c, std::unique_ptr<core::StreamInput> input) {
  const double in_rate_hz = input->sampleRateHz();
  if (c.highpass_enabled && c.highpass_cutoff_hz >= in_rate_hz / 2)
    return core::Error{"audio.highpass_cutoff_hz = " + std::to_string(c.highpass_cutoff_hz) +
                       ": must be below half of the stream's sample rate"};
  auto session = pa::Session::open(c.jack_client_name);
  if (!session) return session.error();
  auto api = pa::resolveHostApi(c.host_api);
  if (!api) return api.error();
  auto out = pa::resolveDevice(c.output_device, *api, false, kChannels, "audio.output_device");
  if (!out) return out.error();

  // The ring holds the target with room for a resync either way; the target is set once the
  // output's block size is known. A fill error within the jitter buffer is not a resync.
  const auto jitter_frames = static_cast<double>(input->jitterFrames());
  const auto block_frames = static_cast<double>(input->blockFrames());
  ClockBridgeSettings bs = c.bridgeSettings(in_rate_hz, c.sample_rate_hz);
  bs.resync_error_frames = std::max(bs.resync_error_frames, jitter_frames + 2 * block_frames);
  // Packets arrive in bursts (the network, the sender's scheduling), so the fill swings by a
  // packet or more around a mean that moves only with the two clocks' drift (ppm). A wide loop
  // would turn those swings into pitch: run at the narrow bandwidth from the start, and bound
  // the correction to what a drifting clock and a start-up error need.
  bs.controller.wide_bandwidth_hz = bs.controller.narrow_bandwidth_hz;
  bs.error_deadband_frames = block_frames;
  bs.controller.max_correction = std::min(bs.controller.max_correction, kMaxStreamCorrection);
  const double top_frames = std::max(c.bridge_target_ms * 1e-3 * in_rate_hz,
                                     jitter_frames + block_frames + pa::kMaxBlockFrames);
  bs.target_fill_frames = static_cast<std::size_t>(jitter_frames + block_frames);
  std::size_t cap = 1024;
  while (static_cast<double>(cap) < 4 * (top_frames + bs.resync_error_frames)) cap <<= 1;
  bs.capacity_frames = cap;
  auto bridge = ClockBridge::create(bs);
  if (!bridge) return bridge.error();

  ChainSettings chain = c.chainSettings();
  chain.sample_rate_hz = in_rate_hz;
  const std::string what = input->status().description;
  auto p = std::make_unique<StreamPassthrough>(std::move(*session), chain, std::move(*bridge),
                                               std::move(input), c.sample_rate_hz,
                                               what + " -> " + pa::describeDevice(*out));
  if (auto st = p->open(c, *out); !st) return st.error();

  // The output's block, once it has called back a few times (or ~2 s on a stalled server).
  const core::TimestampNs t0 = core::Clock::nowNs();
  while (p->status().callback_count < 4 && core::Clock::nowNs() - t0 < 2 * core::kNsPerS)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const double out_block_in_frames =
      static_cast<double>(p->status().frames_per_callback) * in_rate_hz / c.sample_rate_hz;
  const double floor_frames = block_frames + out_block_in_frames;
  const double target_frames =
      std::max(floor_frames + jitter_frames, c.bridge_target_ms * 1e-3 * in_rate_hz);
  p->bridge().setTargetFillFrames(static_cast<std::size_t>(std::ceil(target_frames)));
  LatencyChoice choice;
  choice.bridge_target_ms = 1e3 * target_frames / in_rate_hz;
  choice.device_latency_ms =
      1e3 * static_cast<double>(p->status().frames_per_callback) / c.sample_rate_hz;
  choice.summary = "network input: bridge " + formatMs(choice.bridge_target_ms) + " (one packet " +
                   formatMs(1e3 * block_frames / in_rate_hz) + " + one output block " +
                   formatMs(1e3 * out_block_in_frames / in_rate_hz) + " + jitter buffer " +
                   formatMs(1e3 * jitter_frames / in_rate_hz) + ")";
  p->setLatencyChoice(std::move(choice));
  return std::unique_ptr<Passthrough>(std::move(p));
}

}  // namespace periscope::audio
