// network/video_sender.cpp — appsrc -> encoder -> RTP payloader (NTP-64 extension) -> rtpbin ->
// udpsink, with rtpbin's RTCP sent to and received from the headset on the node's RTCP socket.
#include "network/video_sender.h"

#include <fmt/format.h>
#include <gst/app/gstappsrc.h>
#include <gst/video/video.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstring>
#include <mutex>

#include "network/src/gst_support.h"
#include "network/src/packet_size.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

using detail::GstPtr;

struct VideoSender::Impl {
  NetworkConfig config;
  double fps_hz = 60;
  detail::UdpPair sockets;
  GstPtr<GstElement> pipeline;
  GstElement* appsrc = nullptr;  // borrowed from the pipeline
  int width_px = 0, height_px = 0;
  core::PixelFormat format = core::PixelFormat::kBgr8;
  std::string encoder;
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> frames_refused{0};
  std::atomic<std::uint64_t> key_frame_requests{0};
  std::atomic<std::uint64_t> foreign_rtcp_dropped{0};
  std::atomic<std::uint64_t> srt_callers_refused{0};
  // The resend history (retransmission only), a reference of its own so that stats() on any
  // thread never reads an element the pipeline's teardown freed; set by send()'s thread.
  mutable std::mutex rtx_mutex;
  GstPtr<GstElement> rtx;
  std::string srt_passphrase;  // transport srt only; never logged
  mutable std::mutex error_mutex;
  std::string error;

  ~Impl() {
    if (pipeline) gst_element_set_state(pipeline.get(), GST_STATE_NULL);
  }
};

namespace {

const char* gstFormat(core::PixelFormat f) {
  switch (f) {
    case core::PixelFormat::kBgr8:
      return "BGR";
    case core::PixelFormat::kRgb8:
      return "RGB";
    case core::PixelFormat::kBgra8:
      return "BGRA";
    case core::PixelFormat::kYuyv:
      return "YUY2";
    case core::PixelFormat::kGray8:
      return "GRAY8";
  }
  return "BGR";
}

// The first hardware H.264 encoder installed, if any (each is a drop-in for x264enc here:
// defaults are low-latency on all of them).
std::string hardwareH264Encoder() {
  for (const char* name : {"nvh264enc", "vah264enc", "vaapih264enc", "v4l2h264enc"}) {
    if (GstElementFactory* f = gst_element_factory_find(name)) {
      gst_object_unref(f);
      return name;
    }
  }
  return {};
}

// The parity packets ride the media SSRC between its packets (the encoder renumbers them), so
// they take the payloader's place in front of rtpbin; the headset's rtpbin rebuilds from them.
// Not for raw video: on a LAN its datagram rate is what loses packets, and parity adds to it.
std::string fecChain(const NetworkConfig& c) {
  // Not over SRT: it resends what was lost within srt_latency_ms; parity would only cost bandwidth.
  if (c.fec_percent <= 0 || c.video_codec == VideoCodec::kRaw || c.transport == Transport::kSrt)
    return {};
  return fmt::format(" ! rtpulpfecenc name=fec pt={} percentage={} multipacket=true",
                     kFecPayloadType, c.fec_percent);
}

// The last element in front of rtpbin: the resend history. rtpbin's session turns the headset's
// NACKs into retransmission requests sent upstream, which this element answers from what it
// kept (parity included: a lost parity packet resent costs nothing). Behind the FEC encoder, so
// a resent packet is byte for byte the one that went out, its NTP-64 capture time included.
std::string rtxChain(const NetworkConfig& c) {
  if (!detail::usesRetransmission(c)) return {};
  return fmt::format(" ! rtprtxsend name=rtx max-size-packets=0 max-size-time={}",
                     c.rtx_history_ms);
}

std::string encoderChain(const NetworkConfig& c, double fps_hz, std::string& encoder) {
  const int mtu_bytes = detail::rtpMtuBytes(c);
  if (c.video_codec == VideoCodec::kRaw) {
    encoder.clear();
    return fmt::format("videoconvert ! video/x-raw,format=BGR ! rtpvrawpay name=pay mtu={}{}",
                       mtu_bytes, fecChain(c) + rtxChain(c));
  }
  if (c.video_codec == VideoCodec::kJpeg) {
    encoder = "jpegenc";
    return fmt::format(
        "videoconvert ! video/x-raw,format=I420 ! jpegenc name=enc quality={} ! rtpjpegpay "
        "name=pay mtu={}{}",
        c.jpeg_quality, mtu_bytes, fecChain(c) + rtxChain(c));
  }
  const std::string hw =
      c.h264_encoder == H264Encoder::kAuto ? hardwareH264Encoder() : std::string();
  if (!hw.empty()) {
    encoder = hw;
    return fmt::format(
        "videoconvert ! {} name=enc ! h264parse ! rtph264pay name=pay config-interval=-1 "
        "aggregate-mode=zero-latency mtu={}{}",
        hw, mtu_bytes, fecChain(c) + rtxChain(c));
  }
  encoder = "x264enc";
  (void)fps_hz;
  // Intra refresh: key-int-max is the refresh period (frames for the intra column to sweep the
  // picture once) and no frame is ever a whole key frame, so no frame is much larger than another.
  return fmt::format(
      "videoconvert ! video/x-raw,format=I420 ! x264enc name=enc tune=zerolatency "
      "speed-preset=ultrafast bitrate={} key-int-max={} intra-refresh={} threads=1 "
      "sliced-threads=false ! video/x-h264,profile=constrained-baseline ! rtph264pay name=pay "
      "config-interval=-1 aggregate-mode=zero-latency mtu={}{}",
      c.h264_bitrate_kbps, c.h264_key_interval_frames,
      c.h264_recovery == H264Recovery::kIntraRefresh ? "true" : "false", mtu_bytes,
      fecChain(c) + rtxChain(c));
}

GstPadProbeReturn countKeyFrameRequest(GstPad*, GstPadProbeInfo* info, gpointer user) {
  GstEvent* ev = GST_PAD_PROBE_INFO_EVENT(info);
  if (ev && gst_video_event_is_force_key_unit(ev))
    static_cast<std::atomic<std::uint64_t>*>(user)->fetch_add(1, std::memory_order_relaxed);
  return GST_PAD_PROBE_OK;
}

// A headset that (re)connects over SRT gets a key frame at once: frames sent before it joined
// were dropped, and its RTCP request may take a round trip or, through a relay, not arrive.
void keyFrameForNewCaller(GstElement*, gint, GSocketAddress*, gpointer encoder) {
  GstPad* pad = gst_element_get_static_pad(static_cast<GstElement*>(encoder), "src");
  gst_pad_send_event(pad,
                     gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 0));
  gst_object_unref(pad);
}

}  // namespace

core::Result<std::unique_ptr<VideoSender>> VideoSender::open(const NetworkConfig& config,
                                                             double fps_hz) {
  if (auto st =
          detail::ensureGstreamer({"appsrc", "videoconvert", "rtpbin", "udpsrc", "udpsink",
                                   "rtpvrawpay", "jpegenc", "rtpjpegpay", "x264enc", "rtph264pay"});
      !st)
    return st.error();
  if (config.fec_percent > 0)
    if (auto st = detail::ensureGstreamer({"rtpulpfecenc"}); !st) return st.error();
  if (detail::usesRetransmission(config))
    if (auto st = detail::ensureGstreamer({"rtprtxsend"}); !st) return st.error();
  std::unique_ptr<VideoSender> s(new VideoSender());
  s->impl_ = std::make_unique<Impl>();
  s->impl_->config = config;
  s->impl_->fps_hz = fps_hz;
  if (!detail::isNumericAddress(config.headset_address))
    return core::Error{"network.headset_address = '" + config.headset_address +
                       "': not a numeric IP address"};
  s->impl_->config.mtu_bytes = detail::resolveMtuBytes(config, "video");
  if (config.transport == Transport::kSrt) {
    if (auto st = detail::ensureGstreamer({"srtsink"}); !st) return st.error();
    auto passphrase = detail::srtPassphrase(config);
    if (!passphrase) return passphrase.error();
    s->impl_->srt_passphrase = std::move(*passphrase);
  }
  auto pair = detail::bindRtpAndRtcp(config.node_address, config.node_video_port,
                                     config.transport == Transport::kSrt,
                                     "network.node_address/node_video_port");
  if (!pair) return pair.error();
  s->rtp_port_ = pair->rtp_port;
  s->impl_->sockets = std::move(pair->sockets);
  return s;
}

VideoSender::~VideoSender() = default;

int VideoSender::mtuBytes() const {
  return impl_->config.mtu_bytes;
}

core::Status VideoSender::startPipeline(const core::StereoFrame& first) {
  Impl& m = *impl_;
  const NetworkConfig& c = m.config;
  const int fps = std::max(1, static_cast<int>(std::lround(m.fps_hz)));
  const std::string desc = fmt::format(
      "rtpbin name=rtpbin ntp-time-source=clock-time rtp-profile=avpf "
      "appsrc name=src is-live=true format=time do-timestamp=false block=false max-bytes={} "
      "caps=video/x-raw,format={},width={},height={},framerate={}/1 ! "
      "queue max-size-buffers=2 leaky=downstream ! {} ! rtpbin.send_rtp_sink_0 "
      "rtpbin.send_rtp_src_0 ! {} "
      "rtpbin.send_rtcp_src_0 ! udpsink name=rtcpsink host={} port={} sync=false async=false "
      "close-socket=false "
      "udpsrc name=rtcpsrc close-socket=false ! rtpbin.recv_rtcp_sink_0",
      first.sizeBytes() * 3, gstFormat(first.format), first.width_px, first.height_px, fps,
      encoderChain(c, m.fps_hz, m.encoder),
      c.transport == Transport::kSrt
          ? std::string("srtsink name=rtpsink sync=false async=false")
          : fmt::format("udpsink name=rtpsink host={} port={} sync=false async=false "
                        "close-socket=false",
                        c.headset_address, c.video_port),
      c.headset_address, c.video_port + 1);
  auto parsed = detail::parsePipeline(desc, "video sender pipeline");
  if (!parsed) return parsed.error();
  m.pipeline = std::move(*parsed);
  GstElement* p = m.pipeline.get();
  // rtpbin writes the NTP-64 extension itself from the buffer's running time plus the base time
  // on the pipeline clock (ntp-time-source = clock-time). With a monotonic system clock and a
  // base time of 0, that sum is the frame's core::Clock capture time, which is the PTS.
  GstPtr<GstClock> clock(GST_CLOCK(
      g_object_new(GST_TYPE_SYSTEM_CLOCK, "clock-type", GST_CLOCK_TYPE_MONOTONIC, nullptr)));
  gst_pipeline_use_clock(GST_PIPELINE(p), clock.get());
  gst_element_set_start_time(p, GST_CLOCK_TIME_NONE);
  gst_element_set_base_time(p, 0);
  if (c.transport == Transport::kSrt) {
    detail::quietSrtDebugLog();  // before the passphrase is set: SRT's debug output prints it
    detail::configureSrtListener(detail::childByName(p, "rtpsink"), c, rtp_port_, m.srt_passphrase,
                                 &m.srt_callers_refused);
    if (GstElement* enc = detail::childByName(p, "enc"))
      g_signal_connect(detail::childByName(p, "rtpsink"), "caller-added",
                       G_CALLBACK(keyFrameForNewCaller), enc);
  } else {
    g_object_set(detail::childByName(p, "rtpsink"), "socket", m.sockets.rtp.get(), nullptr);
  }
  g_object_set(detail::childByName(p, "rtcpsink"), "socket", m.sockets.rtcp.get(), nullptr);
  GstElement* rtcpsrc = detail::childByName(p, "rtcpsrc");
  g_object_set(rtcpsrc, "socket", m.sockets.rtcp.get(), nullptr);
  GstPad* rtcp_pad = gst_element_get_static_pad(rtcpsrc, "src");
  detail::filterSender(rtcp_pad, c.headset_address, 0, &m.foreign_rtcp_dropped);
  gst_object_unref(rtcp_pad);
  if (auto st = detail::addNtp64Extension(detail::childByName(p, "pay")); !st) return st;
  // Parity and resends are made in front of rtpbin: the session must send the packets byte for
  // byte as the FEC encoder and the resend history saw them, or a packet rebuilt or resent on
  // the headset gets a wrong capture time (a resend would carry the time it was resent). The
  // payloader has already written the extension from the frame's capture time.
  GstElement* rtx = detail::childByName(p, "rtx");
  if (rtx) {
    GstStructure* map = detail::rtxPayloadTypeMap(c.video_codec);
    g_object_set(rtx, "payload-type-map", map, nullptr);
    gst_structure_free(map);
  }
  if ((c.fec_percent > 0 && c.video_codec != VideoCodec::kRaw) || rtx) {
    GstElement* session = nullptr;
    g_signal_emit_by_name(detail::childByName(p, "rtpbin"), "get-session", 0u, &session);
    if (session) {
      g_object_set(session, "update-ntp64-header-ext", FALSE, nullptr);
      gst_object_unref(session);
    }
  }
  if (GstElement* enc = detail::childByName(p, "enc")) {
    GstPad* pad = gst_element_get_static_pad(enc, "src");
    gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_UPSTREAM, countKeyFrameRequest,
                      &m.key_frame_requests, nullptr);
    gst_object_unref(pad);
  }
  m.appsrc = detail::childByName(p, "src");
  {
    std::lock_guard lock(m.rtx_mutex);
    m.rtx.reset(rtx ? GST_ELEMENT(gst_object_ref(rtx)) : nullptr);
  }
  m.width_px = first.width_px;
  m.height_px = first.height_px;
  m.format = first.format;
  if (gst_element_set_state(p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const std::string why = detail::takeBusError(p);
    return core::Error{"video sender did not start" + (why.empty() ? "" : ": " + why)};
  }
  spdlog::info("robot-node: video {} {}x{} over {} to {}:{} from {}:{}{}, packets of up to {} B",
               core::enumName(kVideoCodecNames, c.video_codec), first.width_px, first.height_px,
               c.transport == Transport::kSrt
                   ? fmt::format("SRT (latency {} ms, AES-128)", c.srt_latency_ms)
                   : std::string("RTP/UDP"),
               c.headset_address, c.video_port, c.node_address, rtp_port_,
               m.encoder.empty() ? "" : " (" + m.encoder + ")",
               c.transport == Transport::kSrt ? detail::kSrtPayloadBytes : c.mtu_bytes);
  return {};
}

core::Status VideoSender::send(const core::StereoFrame& frame) {
  Impl& m = *impl_;
  if (!m.pipeline) {
    if (auto st = startPipeline(frame); !st) {
      // Final: the node reports it and ends rather than retry a pipeline that cannot start.
      {
        std::lock_guard lock(m.rtx_mutex);
        m.rtx.reset();
      }
      if (m.pipeline) gst_element_set_state(m.pipeline.get(), GST_STATE_NULL);
      m.pipeline.reset();
      std::lock_guard lock(m.error_mutex);
      m.error = st.error().message;
      return st;
    }
  }
  if (frame.width_px != m.width_px || frame.height_px != m.height_px || frame.format != m.format) {
    m.frames_refused.fetch_add(1, std::memory_order_relaxed);
    return core::Error{fmt::format("frame {}x{} {} refused: the stream is {}x{} {}", frame.width_px,
                                   frame.height_px, core::pixelFormatName(frame.format), m.width_px,
                                   m.height_px, core::pixelFormatName(m.format))};
  }
  if (std::string why = detail::takeBusError(m.pipeline.get()); !why.empty()) {
    std::lock_guard lock(m.error_mutex);
    if (m.error.empty()) m.error = why;
    return core::Error{"video sender: " + why};
  }
  GstBuffer* buffer = gst_buffer_new_allocate(nullptr, frame.sizeBytes(), nullptr);
  gst_buffer_fill(buffer, 0, frame.pixels.data(), frame.sizeBytes());
  GST_BUFFER_PTS(buffer) =
      static_cast<GstClockTime>(std::max<core::TimestampNs>(0, frame.capture_ns));
  GST_BUFFER_DURATION(buffer) = static_cast<GstClockTime>(core::sToNs(1.0 / m.fps_hz));
  // The capture time rides in the NTP-64 header extension (node core::Clock nanoseconds as
  // 32.32 fixed-point seconds); the headset maps it through the shared clock. The meta is what
  // the extension writes when no rtpbin rewrites it (the same value).
  static GstStaticCaps ntp_caps = GST_STATIC_CAPS("timestamp/x-ntp");
  GstCaps* caps = gst_static_caps_get(&ntp_caps);
  gst_buffer_add_reference_timestamp_meta(buffer, caps, static_cast<GstClockTime>(frame.capture_ns),
                                          GST_CLOCK_TIME_NONE);
  gst_caps_unref(caps);
  if (gst_app_src_push_buffer(GST_APP_SRC(m.appsrc), buffer) != GST_FLOW_OK)
    return core::Error{"video sender: the pipeline refused the frame"};
  m.frames_sent.fetch_add(1, std::memory_order_relaxed);
  return {};
}

VideoSenderStats VideoSender::stats() const {
  VideoSenderStats s;
  s.frames_sent = impl_->frames_sent.load();
  s.frames_refused = impl_->frames_refused.load();
  s.key_frame_requests = impl_->key_frame_requests.load();
  s.foreign_rtcp_dropped = impl_->foreign_rtcp_dropped.load();
  s.srt_callers_refused = impl_->srt_callers_refused.load();
  if (std::lock_guard lock(impl_->rtx_mutex); impl_->rtx) {
    GstElement* rtx = impl_->rtx.get();
    guint requests = 0, resent = 0;
    g_object_get(rtx, "num-rtx-requests", &requests, "num-rtx-packets", &resent, nullptr);
    s.resend_requests = requests;
    s.packets_resent = resent;
  }
  s.encoder = impl_->encoder;
  std::lock_guard lock(impl_->error_mutex);
  s.error = impl_->error;
  return s;
}

}  // namespace periscope::network
