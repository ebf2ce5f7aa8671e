// network/src/network_audio_source.cpp — udpsrc (sender filter) -> rtpbin (jitter buffer, RTCP)
// -> depayloader (NTP-64) -> opusdec (PLC) | raw L16 -> F32 stereo -> appsink, and a delivery
// thread pushing the samples into the passthrough's bridge.
#include "network/network_audio_source.h"

#include <fmt/format.h>
#include <gst/app/gstappsink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "network/shared_clock.h"
#include "network/src/gst_support.h"

namespace periscope::network {

using detail::GstPtr;

struct NetworkAudioSource::Impl {
  NetworkConfig config;
  double rate_hz = 48000;
  detail::UdpPair sockets;
  std::unique_ptr<NodeClockFollower> clock;
  GstPtr<GstElement> pipeline;
  std::thread thread;
  std::atomic<bool> stop{false};

  mutable std::mutex mutex;  // guards state
  core::StreamInputState state = core::StreamInputState::kWaiting;

  std::atomic<std::uint64_t> packets{0};
  std::atomic<std::uint64_t> packets_lost{0};
  std::atomic<std::uint64_t> concealed_frames{0};
  std::atomic<std::uint64_t> late_dropped_frames{0};
  std::atomic<std::uint64_t> foreign_dropped{0};
  std::atomic<std::uint64_t> stalls{0};
  std::atomic<double> network_delay_ms{-1};

  void setState(core::StreamInputState s) {
    std::lock_guard lock(mutex);
    state = s;
  }
  std::size_t framesOf(double ms) const {
    return static_cast<std::size_t>(std::lround(ms * 1e-3 * rate_hz));
  }
  core::Status buildPipeline();
  void run(core::StreamSink& sink);
};

namespace {

std::string decoderChain(AudioCodec codec) {
  if (codec == AudioCodec::kOpus) return "rtpopusdepay name=depay ! opusdec plc=true";
  return "rtpL16depay name=depay";
}

}  // namespace

core::Status NetworkAudioSource::Impl::buildPipeline() {
  const NetworkConfig& c = config;
  const auto latency_ms =
      static_cast<unsigned>(std::max(1.0, std::round(c.audio_jitter_buffer_ms)));
  const std::string desc = fmt::format(
      "rtpbin name=rtpbin latency={} drop-on-latency=true do-lost=true "
      "udpsrc name=rtpsrc close-socket=false caps=\"{}\" ! rtpbin.recv_rtp_sink_0 "
      "udpsrc name=rtcpsrc close-socket=false ! rtpbin.recv_rtcp_sink_0 "
      "rtpbin.send_rtcp_src_0 ! udpsink name=rtcpsink host={} port={} sync=false async=false "
      "close-socket=false "
      "rtpbin. ! {} ! audioconvert ! audio/x-raw,format=F32LE,layout=interleaved,channels=2 ! "
      "appsink name=sink sync=false max-buffers=200 drop=true",
      latency_ms, detail::rtpAudioCaps(c.audio_codec, static_cast<int>(std::lround(rate_hz))),
      c.node_address, c.node_audio_port + 1, decoderChain(c.audio_codec));
  auto parsed = detail::parsePipeline(desc, "network audio pipeline");
  if (!parsed) return parsed.error();
  pipeline = std::move(*parsed);
  GstElement* p = pipeline.get();
  const int node_port = c.check_node_port ? c.node_audio_port : 0;
  GstElement* rtpsrc = detail::childByName(p, "rtpsrc");
  GstElement* rtcpsrc = detail::childByName(p, "rtcpsrc");
  g_object_set(rtpsrc, "socket", sockets.rtp.get(), nullptr);
  g_object_set(rtcpsrc, "socket", sockets.rtcp.get(), nullptr);
  g_object_set(detail::childByName(p, "rtcpsink"), "socket", sockets.rtcp.get(), nullptr);
  GstPad* pad = gst_element_get_static_pad(rtpsrc, "src");
  detail::filterSender(pad, c.node_address, node_port, &foreign_dropped);
  gst_object_unref(pad);
  pad = gst_element_get_static_pad(rtcpsrc, "src");
  detail::filterSender(pad, c.node_address, node_port > 0 ? node_port + 1 : 0, &foreign_dropped);
  gst_object_unref(pad);
  // The depayloader puts each packet's capture time on its output as a reference timestamp
  // meta, which audioconvert and the opus decoder carry to the samples.
  GstElement* depay = detail::childByName(p, "depay");
  if (auto st = detail::addNtp64Extension(depay); !st) return st;
  pad = gst_element_get_static_pad(depay, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, detail::countLostPackets,
                    &packets_lost, nullptr);
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      +[](GstPad*, GstPadProbeInfo*, gpointer user) -> GstPadProbeReturn {
        static_cast<std::atomic<std::uint64_t>*>(user)->fetch_add(1, std::memory_order_relaxed);
        return GST_PAD_PROBE_OK;
      },
      &packets, nullptr);
  gst_object_unref(pad);
  if (gst_element_set_state(p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const std::string why = detail::takeBusError(p);
    return core::Error{"network audio receiver did not start" + (why.empty() ? "" : ": " + why)};
  }
  return {};
}

core::Result<std::unique_ptr<NetworkAudioSource>> NetworkAudioSource::open(
    const NetworkConfig& config, double l16_rate_hz) {
  if (config.audio_codec == AudioCodec::kOff)
    return core::Error{
        "audio.input = \"network\" needs network.audio_codec = \"opus\" or \"l16\" (it is "
        "\"off\")"};
  if (auto st = detail::ensureGstreamer({"rtpbin", "udpsrc", "udpsink", "appsink", "audioconvert",
                                         "rtpopusdepay", "opusdec", "rtpL16depay"});
      !st)
    return st.error();
  if (!detail::isNumericAddress(config.node_address))
    return core::Error{"network.node_address = '" + config.node_address +
                       "': not a numeric IP address"};
  std::unique_ptr<NetworkAudioSource> s(new NetworkAudioSource());
  s->impl_ = std::make_unique<Impl>();
  Impl& m = *s->impl_;
  m.config = config;
  m.rate_hz = config.audio_codec == AudioCodec::kOpus ? 48000.0 : l16_rate_hz;
  auto pair = detail::bindUdpPair(config.headset_address, config.audio_port,
                                  "network.headset_address/audio_port");
  if (!pair) return pair.error();
  m.sockets = std::move(*pair);
  auto clock = NodeClockFollower::start(config.node_address, config.clock_port);
  if (!clock) return clock.error();
  m.clock = std::move(*clock);
  return s;
}

NetworkAudioSource::~NetworkAudioSource() {
  stop();
}

double NetworkAudioSource::sampleRateHz() const {
  return impl_->rate_hz;
}
std::size_t NetworkAudioSource::blockFrames() const {
  return impl_->framesOf(impl_->config.audio_packet_ms);
}
std::size_t NetworkAudioSource::jitterFrames() const {
  return impl_->framesOf(impl_->config.audio_jitter_buffer_ms);
}
int NetworkAudioSource::audioPort() const {
  return detail::localPort(impl_->sockets.rtp.get());
}

core::StreamInputStatus NetworkAudioSource::status() const {
  const Impl& m = *impl_;
  core::StreamInputStatus s;
  {
    std::lock_guard lock(m.mutex);
    s.state = m.state;
  }
  s.packets_received = m.packets.load();
  s.packets_lost = m.packets_lost.load();
  s.concealed_frames = m.concealed_frames.load();
  s.late_dropped_frames = m.late_dropped_frames.load();
  s.foreign_dropped = m.foreign_dropped.load();
  s.stalls = m.stalls.load();
  s.network_delay_ms = m.network_delay_ms.load();
  s.description =
      fmt::format("network {} from {}:{}", core::enumName(kAudioCodecNames, m.config.audio_codec),
                  m.config.node_address, m.config.node_audio_port);
  return s;
}

core::Status NetworkAudioSource::start(core::StreamSink& sink) {
  Impl& m = *impl_;
  if (m.thread.joinable()) return {};
  if (auto st = m.buildPipeline(); !st) return st;
  m.stop.store(false);
  m.setState(core::StreamInputState::kWaiting);
  m.thread = std::thread([&m, &sink] { m.run(sink); });
  return {};
}

void NetworkAudioSource::stop() noexcept {
  Impl& m = *impl_;
  if (m.thread.joinable()) {
    m.stop.store(true);
    m.thread.join();
  }
  if (m.pipeline) gst_element_set_state(m.pipeline.get(), GST_STATE_NULL);
  m.pipeline.reset();
}

void NetworkAudioSource::Impl::run(core::StreamSink& sink) {
  GstElement* appsink = detail::childByName(pipeline.get(), "sink");
  static GstStaticCaps ntp_caps = GST_STATIC_CAPS("timestamp/x-ntp");
  GstCaps* ntp = gst_static_caps_get(&ntp_caps);
  std::vector<float> block;
  const core::DurationNs stall_ns = core::msToNs(config.audio_stall_ms);
  const core::DurationNs too_late_ns = core::msToNs(config.audio_jitter_buffer_ms + 200.0);
  const double max_gap_ns = 1e6 * (config.audio_jitter_buffer_ms + 100.0);
  const double frame_ns = 1e9 / rate_hz;
  // The node's sample timeline: where (in node capture time) the next block should start. The
  // sender stamps packets on a sample-counted timeline, so a jump in it is a gap in the audio.
  bool have_expected = false;
  double expected_capture_ns = 0;
  core::TimestampNs last_delivery_ns = 0;
  bool playing = false;
  while (!stop.load()) {
    GstSample* sample = gst_app_sink_try_pull_sample(GST_APP_SINK(appsink), 10 * GST_MSECOND);
    const core::TimestampNs now = core::Clock::nowNs();
    if (sample) {
      GstBuffer* buffer = gst_sample_get_buffer(sample);
      GstMapInfo map;
      if (buffer && gst_buffer_map(buffer, &map, GST_MAP_READ)) {
        const std::size_t frames = map.size / (2 * sizeof(float));
        // Concealment from the decoder carries no capture time: it continues the timeline.
        GstReferenceTimestampMeta* meta = gst_buffer_get_reference_timestamp_meta(buffer, ntp);
        const double capture_ns = meta            ? static_cast<double>(meta->timestamp)
                                  : have_expected ? expected_capture_ns
                                                  : -1.0;
        const ClockEstimate est = clock->estimate();
        // Concealment with no timeline to continue follows a stall: it covers the outage, which
        // is over; playing it now would only add delay.
        bool late = !meta && !have_expected;
        // Until the node's clock is followed no sample's age is known, and what waited in the
        // socket since it was bound (the node may have been sending for a while) would fill the
        // bridge with old audio: drop it, as the video source drops frames before the clock.
        if (!est.synchronised) late = true;
        if (meta && est.synchronised) {
          const double delay_ns =
              static_cast<double>(now) - (capture_ns - static_cast<double>(est.offset_ns));
          network_delay_ms.store(delay_ns * 1e-6, std::memory_order_relaxed);
          late = delay_ns > static_cast<double>(too_late_ns);
        }
        if (late) {
          late_dropped_frames.fetch_add(frames, std::memory_order_relaxed);
          have_expected = false;
        } else {
          // A gap the decoder did not conceal (l16 loss): silence in its place, so the samples
          // after it keep their time. A longer gap is an outage: the bridge ran dry and refills.
          std::size_t gap_frames = 0;
          if (meta && have_expected) {
            const double gap_ns = capture_ns - expected_capture_ns;
            if (gap_ns > 0.5 * frame_ns * static_cast<double>(frames) && gap_ns < max_gap_ns)
              gap_frames = static_cast<std::size_t>(std::lround(gap_ns / frame_ns));
          }
          block.assign((gap_frames + frames) * 2, 0.0f);
          std::memcpy(block.data() + gap_frames * 2, map.data, frames * 2 * sizeof(float));
          concealed_frames.fetch_add(gap_frames, std::memory_order_relaxed);
          sink.push(block.data(), gap_frames + frames, now);
          if (capture_ns >= 0) {
            have_expected = true;
            expected_capture_ns = capture_ns + static_cast<double>(frames) * frame_ns;
          }
          last_delivery_ns = now;
          if (!playing) {
            playing = true;
            setState(core::StreamInputState::kPlaying);
          }
        }
        gst_buffer_unmap(buffer, &map);
      }
      gst_sample_unref(sample);
    }
    if (playing && now - last_delivery_ns > stall_ns) {
      playing = false;
      have_expected = false;
      stalls.fetch_add(1, std::memory_order_relaxed);
      setState(core::StreamInputState::kStalled);
    }
    if (std::string why = detail::takeBusError(pipeline.get()); !why.empty()) {
      // A decoder or network error: report it, rebuild the receiver on the same sockets.
      spdlog::warn("network audio: {}; restarting the receiver", why);
      gst_element_set_state(pipeline.get(), GST_STATE_NULL);
      pipeline.reset();
      if (auto st = buildPipeline(); !st) {
        spdlog::error("network audio: {}", st.error().message);
        setState(core::StreamInputState::kStalled);
        break;
      }
      appsink = detail::childByName(pipeline.get(), "sink");
    }
  }
  gst_caps_unref(ntp);
}

}  // namespace periscope::network
