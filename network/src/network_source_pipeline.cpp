// network/src/network_source_pipeline.cpp — udpsrc (sender filter) or srtsrc -> rtpbin (jitter
// buffer, RTX, FEC, RTCP) -> depayloader (NTP-64 capture times) -> decoder -> appsink.
#include <fmt/format.h>
#include <gst/rtp/gstrtpbuffer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "network/src/gst_support.h"
#include "network/src/loss_books.h"
#include "network/src/network_source_impl.h"
#include "network/src/raw_frame_guard.h"
#include "network/src/rtcp_pacing.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

namespace {

std::string decoderChain(const NetworkConfig& c) {
  if (c.video_codec == VideoCodec::kRaw) return "rtpvrawdepay name=depay";
  if (c.video_codec == VideoCodec::kJpeg) return "rtpjpegdepay name=depay ! jpegdec";
  if (c.h264_recovery == H264Recovery::kIntraRefresh)
    // No key frame will come: decode on through a loss. The decoder drops the pictures it had to
    // conceal itself; those the loss touched through their references are dropped in run().
    return "rtph264depay name=depay request-keyframe=false wait-for-keyframe=false ! avdec_h264 "
           "max-threads=1 output-corrupt=false";
  const bool conceal = c.h264_conceal_loss;
  // Frame threading would hold frames back. A loss asks the node for a key frame either way;
  // meanwhile `conceal` shows the decoder's concealed pictures (artifacts, no freeze), else
  // broken pictures are dropped and the last good frame stays up until the key frame.
  return fmt::format(
      "rtph264depay name=depay request-keyframe=true wait-for-keyframe={} ! avdec_h264 "
      "max-threads=1 output-corrupt={}",
      conceal ? "false" : "true", conceal ? "true" : "false");
}

// The capture time in an RTP packet's NTP-64 extension (id 1), if it has one.
bool readNtp64(GstBuffer* b, core::TimestampNs& capture_ns) {
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  if (!gst_rtp_buffer_map(b, GST_MAP_READ, &rtp)) return false;
  gpointer data = nullptr;
  guint size = 0;
  const bool found =
      gst_rtp_buffer_get_extension_onebyte_header(&rtp, 1, 0, &data, &size) && size == 8;
  if (found)
    capture_ns = static_cast<core::TimestampNs>(
        gst_util_uint64_scale(GST_READ_UINT64_BE(data), GST_SECOND, G_GUINT64_CONSTANT(1) << 32));
  gst_rtp_buffer_unmap(&rtp);
  return found;
}

// Parity packets pass the jitter buffer like media ones and need a clock rate there; resent
// packets (RTX) need one in the session, which sees them before they are put back in place.
GstCaps* auxPayloadMap(GstElement*, guint, guint pt, gpointer) {
  const char* encoding = nullptr;
  if (pt == static_cast<guint>(kFecPayloadType))
    encoding = "ULPFEC";
  else if (pt == static_cast<guint>(kRtxPayloadType) ||
           pt == static_cast<guint>(kFecRtxPayloadType))
    encoding = "RTX";
  if (!encoding) return nullptr;
  return gst_caps_new_simple("application/x-rtp", "media", G_TYPE_STRING, "video", "clock-rate",
                             G_TYPE_INT, 90000, "payload", G_TYPE_INT, static_cast<int>(pt),
                             "encoding-name", G_TYPE_STRING, encoding, nullptr);
}

// The headset's rtpbin session (RTCP rate) and FEC storage (how long packets are kept).
void tuneSessionAndStorage(GstElement* rtpbin, unsigned latency_ms) {
  // How often the headset may send feedback (key frame requests, NACKs): headsetRtcpPacing.
  const detail::RtcpPacing pacing = detail::headsetRtcpPacing();
  GstElement* session = nullptr;
  g_signal_emit_by_name(rtpbin, "get-session", 0u, &session);
  if (session) {
    g_object_set(session, "rtcp-fraction", pacing.bandwidth_bits_per_s, "rtcp-min-interval",
                 static_cast<guint64>(pacing.min_interval_ms * GST_MSECOND), nullptr);
    gst_object_unref(session);
  }
  // The storage must keep a packet for as long as the jitter buffer may still call it lost.
  GstElement* storage = nullptr;
  g_signal_emit_by_name(rtpbin, "get-storage", 0u, &storage);
  if (storage) {
    g_object_set(storage, "size-time", static_cast<guint64>(latency_ms + 200) * GST_MSECOND,
                 nullptr);
    gst_object_unref(storage);
  }
}

}  // namespace

// ULPFEC rebuilds lost packets behind the jitter buffer (its packet-lost events say which) from
// the packets rtpbin's storage kept.
GstElement* NetworkSource::Impl::makeFecDecoder(GstElement* rtpbin, guint session, gpointer self) {
  GstElement* dec = gst_element_factory_make("rtpulpfecdec", nullptr);
  if (!dec) return nullptr;
  GObject* storage = nullptr;
  g_signal_emit_by_name(rtpbin, "get-internal-storage", session, &storage);
  g_object_set(dec, "pt", kFecPayloadType, "storage", storage, nullptr);
  if (storage) g_object_unref(storage);
  auto& m = *static_cast<Impl*>(self);
  std::lock_guard lock(m.fec_mutex);
  m.fec_decoders.emplace_back(GST_ELEMENT(gst_object_ref(dec)));
  return dec;
}

// Resent packets (RTX) come on the node's RTX SSRC; rtprtxreceive, between the session and the
// SSRC demuxer, puts each back under its original SSRC, payload type and sequence number, so
// the jitter buffer sees the gap filled. It pairs the RTX SSRC with the media one through the
// jitter buffer's requests passing it upstream, and drops resends nobody asked for.
GstElement* NetworkSource::Impl::makeRtxReceiver(GstElement*, guint session, gpointer self) {
  GstElement* rtx = gst_element_factory_make("rtprtxreceive", nullptr);
  if (!rtx) return nullptr;
  auto& m = *static_cast<Impl*>(self);
  GstStructure* map = detail::rtxPayloadTypeMap(m.config.video_codec);
  g_object_set(rtx, "payload-type-map", map, nullptr);
  gst_structure_free(map);
  // rtpbin wants a bin with pads sink_<session> and src_<session>.
  GstElement* bin = gst_bin_new(nullptr);
  gst_bin_add(GST_BIN(bin), rtx);
  for (const char* dir : {"sink", "src"}) {
    GstPad* pad = gst_element_get_static_pad(rtx, dir);
    const std::string name = fmt::format("{}_{}", dir, session);
    gst_element_add_pad(bin, gst_ghost_pad_new(name.c_str(), pad));
    gst_object_unref(pad);
  }
  std::lock_guard lock(m.fec_mutex);
  m.rtx_receivers.emplace_back(GST_ELEMENT(gst_object_ref(rtx)));
  return bin;
}

// rtpbin makes one source pad per sender SSRC and payload type. A node that restarts (or an SRT
// connection that returns) is a new SSRC: its pad replaces the old one in front of the
// depayloader, so the picture comes back instead of waiting on a sender that is gone. Only the
// media payload type's pad is linked: another type on the same SSRC must not take the
// depayloader from it.
void NetworkSource::Impl::linkNewSender(GstElement*, GstPad* pad, gpointer self) {
  auto& m = *static_cast<Impl*>(self);
  gchar* name = gst_pad_get_name(pad);
  unsigned session = 0, ssrc = 0, pt = 0;
  const bool received = std::sscanf(name, "recv_rtp_src_%u_%u_%u", &session, &ssrc, &pt) == 3;
  g_free(name);
  // rtpbin's request pads (the RTP and RTCP pads linked in buildPipeline) are none of ours.
  if (!received) return;
  const bool media = static_cast<int>(pt) == detail::rtpPayloadType(m.config.video_codec);
  if (!media) {
    // ULPFEC parity rides the media SSRC through the jitter buffer (so its sequence numbers
    // leave no gaps there) and the FEC decoder (which rebuilds from rtpbin's storage, not from
    // these); past it, it is dropped here rather than stall on an unlinked pad.
    gst_pad_add_probe(
        pad,
        static_cast<GstPadProbeType>(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST),
        +[](GstPad*, GstPadProbeInfo*, gpointer) { return GST_PAD_PROBE_DROP; }, nullptr, nullptr);
    return;
  }
  GstPad* sink = gst_element_get_static_pad(detail::childByName(m.pipeline.get(), "depay"), "sink");
  if (GstPad* old = gst_pad_get_peer(sink)) {
    gst_pad_unlink(old, sink);
    gst_object_unref(old);
  }
  gst_pad_link(pad, sink);
  gst_object_unref(sink);
}

core::Status NetworkSource::Impl::buildPipeline() {
  const NetworkConfig& c = config;
  const bool srt = c.transport == Transport::kSrt;
  const std::string caps = detail::rtpCaps(c.video_codec, raw_width_px, raw_height_px);
  const bool rtx = detail::usesRetransmission(c);
  const auto latency_ms = static_cast<unsigned>(std::max(
      1.0,
      std::round(rtx ? std::max<double>(c.jitter_buffer_ms, c.rtx_wait_ms) : c.jitter_buffer_ms)));
  // The sources and the RTCP sink are linked to rtpbin below, once the RTX receiver can be
  // asked for (rtpbin asks when the RTP sink pad is requested, RTP first).
  const std::string desc = fmt::format(
      "rtpbin name=rtpbin latency={} {} do-lost=true do-retransmission={} rtp-profile=avpf "
      "{} "
      "udpsrc name=rtcpsrc close-socket=false "
      "udpsink name=rtcpsink host={} port={} sync=false async=false close-socket=false "
      "{} ! videoconvert ! video/x-raw,format=BGR ! appsink name=sink sync=false "
      "max-buffers=2 drop=true",
      latency_ms,
      // SRT has already reordered, resent and paced the packets (it delivers them on its own
      // schedule, in bursts after a resend): the jitter buffer must not take a burst for late
      // packets and drop them, which for h264 costs a key frame.
      srt ? "drop-on-latency=false buffer-mode=none"
      // With retransmission the jitter buffer must not drop the packets queued behind one it
      // waits for (its lost timers bound the wait); that dropping cost 3-10 key frames in 20 s.
      : rtx ? "drop-on-latency=false"
            : "drop-on-latency=true",
      rtx ? "true" : "false",
      srt ? fmt::format("srtsrc name=rtpsrc ! capsfilter name=rtpin caps=\"{}\"", caps)
          : fmt::format("udpsrc name=rtpsrc close-socket=false caps=\"{}\"", caps),
      c.node_address, c.node_video_port + 1, decoderChain(c));
  auto parsed = detail::parsePipeline(desc, "network receiver pipeline");
  if (!parsed) return parsed.error();
  pipeline = std::move(*parsed);
  GstElement* p = pipeline.get();
  const int node_port = c.check_node_port ? c.node_video_port : 0;
  GstElement* rtpsrc = detail::childByName(p, "rtpsrc");
  GstElement* rtcpsrc = detail::childByName(p, "rtcpsrc");
  if (srt) {
    // The SRT socket is connected to node_address:node_video_port; SRT itself drops anything
    // else arriving on it, so there is no sender to filter here.
    detail::quietSrtDebugLog();  // before the passphrase is set: SRT's debug output prints it
    detail::configureSrtCaller(rtpsrc, c, video_port, srt_passphrase);
  } else {
    g_object_set(rtpsrc, "socket", sockets.rtp.get(), nullptr);
    GstPad* rtp_pad = gst_element_get_static_pad(rtpsrc, "src");
    detail::filterSender(rtp_pad, c.node_address, node_port, &foreign_dropped);
    gst_object_unref(rtp_pad);
  }
  g_object_set(rtcpsrc, "socket", sockets.rtcp.get(), nullptr);
  g_object_set(detail::childByName(p, "rtcpsink"), "socket", sockets.rtcp.get(), nullptr);
  GstPad* pad = gst_element_get_static_pad(rtcpsrc, "src");
  detail::filterSender(pad, c.node_address, node_port > 0 ? node_port + 1 : 0, &foreign_dropped);
  gst_object_unref(pad);
  GstElement* depay = detail::childByName(p, "depay");
  GstElement* rtpbin = detail::childByName(p, "rtpbin");
  if (rtx) g_signal_connect(rtpbin, "request-aux-receiver", G_CALLBACK(makeRtxReceiver), this);
  if (!gst_element_link_pads(detail::childByName(p, srt ? "rtpin" : "rtpsrc"), "src", rtpbin,
                             "recv_rtp_sink_0") ||
      !gst_element_link_pads(rtcpsrc, "src", rtpbin, "recv_rtcp_sink_0") ||
      !gst_element_link_pads(rtpbin, "send_rtcp_src_0", detail::childByName(p, "rtcpsink"), "sink"))
    return core::Error{"network receiver: the RTP and RTCP elements do not link to rtpbin"};
  g_signal_connect(rtpbin, "pad-added", G_CALLBACK(linkNewSender), this);
  g_signal_connect(rtpbin, "request-fec-decoder", G_CALLBACK(makeFecDecoder), this);
  g_signal_connect(rtpbin, "new-jitterbuffer", G_CALLBACK(watchJitterBuffer), &packets_missing);
  g_signal_connect(rtpbin, "request-pt-map", G_CALLBACK(auxPayloadMap), nullptr);
  tuneSessionAndStorage(rtpbin, latency_ms);
  if (auto st = detail::addNtp64Extension(depay); !st) return st;
  if (c.video_codec == VideoCodec::kRaw)
    detail::RawFrameGuard::attach(depay, std::size_t{3} * raw_width_px * raw_height_px,
                                  &frames_damaged_dropped);
  pad = gst_element_get_static_pad(depay, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, detail::countLostPackets,
                    &packets_lost, nullptr);
  depay_numbering.missing = &packets_missing;
  depay_numbering.announced = &packets_lost;
  depay_numbering.rebuilt = [this] {
    readFecRecovered();
    return packets_recovered.load(std::memory_order_relaxed);
  };
  depay_numbering.silent = &packets_lost_silently;
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, renumberMediaPackets, &depay_numbering,
                    nullptr);
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, noteLossForDepay, &depay_numbering,
                    nullptr);
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      +[](GstPad*, GstPadProbeInfo* info, gpointer user) -> GstPadProbeReturn {
        GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
        core::TimestampNs capture_ns = 0;
        if (!b || !readNtp64(b, capture_ns)) return GST_PAD_PROBE_OK;
        // The frame's PTS becomes its capture time (node clock), which the decoder carries
        // through: the jitter buffer's own PTS may repeat across frames (it never lets PTS go
        // back, and SRT delivers in bursts), and a repeated key would give one frame another's
        // capture time.
        b = gst_buffer_make_writable(b);
        GST_BUFFER_PTS(b) = static_cast<GstClockTime>(std::max<core::TimestampNs>(0, capture_ns));
        GST_PAD_PROBE_INFO_DATA(info) = b;
        static_cast<Impl*>(user)->rememberStamp(GST_BUFFER_PTS(b), capture_ns);
        return GST_PAD_PROBE_OK;
      },
      this, nullptr);
  gst_object_unref(pad);
  if (gst_element_set_state(p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const std::string why = detail::takeBusError(p);
    return core::Error{"network receiver did not start" + (why.empty() ? "" : ": " + why)};
  }
  return {};
}

}  // namespace periscope::network
