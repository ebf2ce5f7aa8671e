// network/src/audio_sender.cpp — appsrc (F32 stereo) -> opusenc | S16BE -> RTP payloader (NTP-64)
// -> rtpbin -> udpsink, with rtpbin's RTCP sent to and received from the headset.
#include "network/audio_sender.h"

#include <fmt/format.h>
#include <gst/app/gstappsrc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "network/src/gst_support.h"
#include "network/src/packet_size.h"

namespace periscope::network {

using detail::GstPtr;

struct AudioSender::Impl {
  NetworkConfig config;
  double rate_hz = 48000;
  detail::UdpPair sockets;
  GstPtr<GstElement> pipeline;
  GstElement* appsrc = nullptr;  // borrowed from the pipeline
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> foreign_rtcp_dropped{0};
  // The PTS timeline (send() thread only): sample-counted from an anchor, so RTP timestamps
  // advance by exactly the frames sent; the anchor follows the capture times slowly (the
  // microphone's clock drifts against CLOCK_MONOTONIC) and jumps only after a capture gap.
  bool anchored = false;
  double anchor_ns = 0;
  std::uint64_t frames_since_anchor = 0;
  mutable std::mutex error_mutex;
  std::string error;

  ~Impl() {
    if (pipeline) gst_element_set_state(pipeline.get(), GST_STATE_NULL);
  }
  core::Status startPipeline();
};

namespace {

std::string encoderChain(const NetworkConfig& c, double rate_hz) {
  if (c.audio_codec == AudioCodec::kOpus)
    return fmt::format(
        "audioconvert ! audioresample ! audio/x-raw,rate=48000,channels=2 ! opusenc name=enc "
        "audio-type=restricted-lowdelay frame-size={} bitrate={} ! rtpopuspay name=pay mtu={}",
        c.audio_packet_ms, c.opus_bitrate_kbps * 1000, c.mtu_bytes - detail::kRtpGrowthBytes);
  const auto ptime_ns = static_cast<std::int64_t>(c.audio_packet_ms) * 1'000'000;
  return fmt::format(
      "audioconvert ! audio/x-raw,format=S16BE,channels=2,rate={} ! rtpL16pay name=pay mtu={} "
      "min-ptime={} max-ptime={}",
      static_cast<int>(std::lround(rate_hz)), c.mtu_bytes - detail::kRtpGrowthBytes, ptime_ns,
      ptime_ns);
}

}  // namespace

core::Result<std::unique_ptr<AudioSender>> AudioSender::open(const NetworkConfig& config,
                                                             double sample_rate_hz) {
  if (config.audio_codec == AudioCodec::kOff)
    return core::Error{"network.audio_codec = \"off\": no audio is sent"};
  if (config.audio_codec == AudioCodec::kOpus && config.audio_packet_ms != 5 &&
      config.audio_packet_ms != 10 && config.audio_packet_ms != 20 &&
      config.audio_packet_ms != 40 && config.audio_packet_ms != 60)
    return core::Error{"network.audio_packet_ms = " + std::to_string(config.audio_packet_ms) +
                       ": opus frames are 5, 10, 20, 40 or 60 ms"};
  if (auto st =
          detail::ensureGstreamer({"appsrc", "audioconvert", "audioresample", "rtpbin", "udpsrc",
                                   "udpsink", "opusenc", "rtpopuspay", "rtpL16pay"});
      !st)
    return st.error();
  if (!detail::isNumericAddress(config.headset_address))
    return core::Error{"network.headset_address = '" + config.headset_address +
                       "': not a numeric IP address"};
  std::unique_ptr<AudioSender> s(new AudioSender());
  s->impl_ = std::make_unique<Impl>();
  s->impl_->config = config;
  if (config.mtu_bytes == 0) s->impl_->config.mtu_bytes = detail::resolveMtuBytes(config, "audio");
  s->impl_->rate_hz = sample_rate_hz;
  auto pair = detail::bindUdpPair(config.node_address, config.node_audio_port,
                                  "network.node_address/node_audio_port");
  if (!pair) return pair.error();
  s->rtp_port_ = detail::localPort(pair->rtp.get());
  s->impl_->sockets = std::move(*pair);
  if (auto st = s->impl_->startPipeline(); !st) return st.error();
  spdlog::info("robot-node: audio {} {:.0f} Hz, {} ms packets, to {}:{} from {}:{}",
               core::enumName(kAudioCodecNames, config.audio_codec), sample_rate_hz,
               config.audio_packet_ms, config.headset_address, config.audio_port,
               config.node_address, s->rtp_port_);
  return s;
}

AudioSender::~AudioSender() = default;

core::Status AudioSender::Impl::startPipeline() {
  const NetworkConfig& c = config;
  const std::string desc = fmt::format(
      "rtpbin name=rtpbin ntp-time-source=clock-time "
      "appsrc name=src is-live=true format=time do-timestamp=false block=false max-bytes={} "
      "caps=audio/x-raw,format=F32LE,layout=interleaved,channels=2,rate={} ! "
      "queue max-size-time=200000000 max-size-buffers=0 max-size-bytes=0 leaky=downstream ! "
      "{} ! rtpbin.send_rtp_sink_0 "
      "rtpbin.send_rtp_src_0 ! udpsink name=rtpsink host={} port={} sync=false async=false "
      "close-socket=false "
      "rtpbin.send_rtcp_src_0 ! udpsink name=rtcpsink host={} port={} sync=false async=false "
      "close-socket=false "
      "udpsrc name=rtcpsrc close-socket=false ! rtpbin.recv_rtcp_sink_0",
      static_cast<std::size_t>(rate_hz) * 2 * sizeof(float), static_cast<int>(std::lround(rate_hz)),
      encoderChain(c, rate_hz), c.headset_address, c.audio_port, c.headset_address,
      c.audio_port + 1);
  auto parsed = detail::parsePipeline(desc, "audio sender pipeline");
  if (!parsed) return parsed.error();
  pipeline = std::move(*parsed);
  GstElement* p = pipeline.get();
  // As for video (network/video_sender.cpp): a monotonic pipeline clock with base time 0 makes
  // the running time rtpbin writes into the NTP-64 extension the buffer's core::Clock PTS.
  GstPtr<GstClock> clock(GST_CLOCK(
      g_object_new(GST_TYPE_SYSTEM_CLOCK, "clock-type", GST_CLOCK_TYPE_MONOTONIC, nullptr)));
  gst_pipeline_use_clock(GST_PIPELINE(p), clock.get());
  gst_element_set_start_time(p, GST_CLOCK_TIME_NONE);
  gst_element_set_base_time(p, 0);
  g_object_set(detail::childByName(p, "rtpsink"), "socket", sockets.rtp.get(), nullptr);
  g_object_set(detail::childByName(p, "rtcpsink"), "socket", sockets.rtcp.get(), nullptr);
  GstElement* rtcpsrc = detail::childByName(p, "rtcpsrc");
  g_object_set(rtcpsrc, "socket", sockets.rtcp.get(), nullptr);
  GstPad* rtcp_pad = gst_element_get_static_pad(rtcpsrc, "src");
  detail::filterSender(rtcp_pad, c.headset_address, 0, &foreign_rtcp_dropped);
  gst_object_unref(rtcp_pad);
  if (auto st = detail::addNtp64Extension(detail::childByName(p, "pay")); !st) return st;
  appsrc = detail::childByName(p, "src");
  if (gst_element_set_state(p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const std::string why = detail::takeBusError(p);
    return core::Error{"audio sender did not start" + (why.empty() ? "" : ": " + why)};
  }
  return {};
}

core::Status AudioSender::send(const float* interleaved, std::size_t frames,
                               core::TimestampNs first_capture_ns) {
  Impl& m = *impl_;
  if (frames == 0) return {};
  if (std::string why = detail::takeBusError(m.pipeline.get()); !why.empty()) {
    std::lock_guard lock(m.error_mutex);
    if (m.error.empty()) m.error = why;
    return core::Error{"audio sender: " + why};
  }
  const std::size_t bytes = frames * 2 * sizeof(float);
  GstBuffer* buffer = gst_buffer_new_allocate(nullptr, bytes, nullptr);
  gst_buffer_fill(buffer, 0, interleaved, bytes);
  const double frame_ns = 1e9 / m.rate_hz;
  const double expected_ns = m.anchor_ns + static_cast<double>(m.frames_since_anchor) * frame_ns;
  const double error_ns = static_cast<double>(first_capture_ns) - expected_ns;
  if (!m.anchored || std::fabs(error_ns) > 20e6) {
    m.anchored = true;
    m.anchor_ns = static_cast<double>(first_capture_ns);
    m.frames_since_anchor = 0;
  } else {
    m.anchor_ns += error_ns / 128;  // a callback's jitter averages out; drift is followed
  }
  const double pts_ns = m.anchor_ns + static_cast<double>(m.frames_since_anchor) * frame_ns;
  m.frames_since_anchor += frames;
  GST_BUFFER_PTS(buffer) = static_cast<GstClockTime>(std::max(0.0, pts_ns));
  GST_BUFFER_DURATION(buffer) =
      static_cast<GstClockTime>(1e9 * static_cast<double>(frames) / m.rate_hz);
  if (gst_app_src_push_buffer(GST_APP_SRC(m.appsrc), buffer) != GST_FLOW_OK)
    return core::Error{"audio sender: the pipeline refused the samples"};
  m.frames_sent.fetch_add(frames, std::memory_order_relaxed);
  return {};
}

AudioSenderStats AudioSender::stats() const {
  AudioSenderStats s;
  s.frames_sent = impl_->frames_sent.load();
  s.foreign_rtcp_dropped = impl_->foreign_rtcp_dropped.load();
  std::lock_guard lock(impl_->error_mutex);
  s.error = impl_->error;
  return s;
}

}  // namespace periscope::network
