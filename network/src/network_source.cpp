// network/network_source.cpp — udpsrc (sender filter) -> rtpbin (jitter buffer, RTX, RTCP) ->
// depayloader (NTP-64) -> decoder -> appsink, and a thread moving decoded frames into the
// mailbox with capture times in the headset's clock.
#include "network/network_source.h"

#include <fmt/format.h>
#include <gst/app/gstappsink.h>
#include <gst/rtp/gstrtpbuffer.h>
#include <gst/video/video.h>
#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "network/network_telemetry.h"
#include "network/src/gst_support.h"
#include "network/src/rtcp_pacing.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

using detail::GstPtr;

namespace {
// How the packets in front of the depayloader are numbered (renumberMediaPackets).
struct DepayNumbering {
  std::uint16_t next_seq = 0;
  bool loss_pending = false;  // a packet-lost event passed: the next packet is DISCONT
  // Losses nobody announced. Every packet missing behind the jitter buffers (`missing`, their
  // sequence gaps, parity included) was either rebuilt by FEC (`rebuilt()`), announced by a
  // packet-lost event (`announced`), or dropped without a word (late, or over the latency). The
  // FEC decoder clears the DISCONT mark of the packet after one it rebuilt, so a silent drop next
  // to a rebuilt packet would reach the depayloader unmarked: a frame with a hole, concealed
  // with the previous picture under this frame's capture time. Such a deficit marks DISCONT.
  const std::atomic<std::uint64_t>* missing = nullptr;
  const std::atomic<std::uint64_t>* announced = nullptr;
  std::function<std::uint64_t()> rebuilt;
  std::atomic<std::uint64_t>* silent = nullptr;  // the deficit, counted
  std::int64_t deficit_marked = 0;
  std::uint64_t missing_seen = 0;  // `missing` when the books were last read
};
}  // namespace

struct NetworkSource::Impl {
  NetworkConfig config;
  int raw_width_px = 0, raw_height_px = 0;
  core::TelemetryStream* telemetry = nullptr;
  std::string name;
  detail::UdpPair sockets;  // transport srt: RTCP only (SRT binds video_port itself)
  int video_port = 0;
  std::string srt_passphrase;  // transport srt only; never logged
  std::unique_ptr<NodeClockFollower> clock;
  GstPtr<GstElement> pipeline;
  std::thread thread;
  std::atomic<bool> stop{false};

  mutable std::mutex mutex;  // guards state, reason and clock_estimate
  core::SourceState state = core::SourceState::kStopped;
  std::string reason;
  ClockEstimate clock_estimate;
  std::string srt_problem;  // SRT's latest complaint (wrong passphrase, peer gone), "" if none

  std::atomic<std::uint64_t> frames{0};
  std::atomic<std::uint64_t> frames_before_clock{0};
  std::atomic<std::uint64_t> frames_without_time{0};
  std::atomic<std::uint64_t> foreign_dropped{0};
  std::atomic<std::uint64_t> packets_lost{0};
  std::atomic<std::uint64_t> packets_recovered{0};
  std::atomic<std::uint64_t> packets_missing{0};        // in the jitter buffers' output gaps
  std::atomic<std::uint64_t> packets_lost_silently{0};  // of those: never announced nor rebuilt
  std::atomic<std::uint64_t> frames_damaged_dropped{0};
  DepayNumbering depay_numbering;  // the depayloader's streaming thread only
  // The FEC decoders rtpbin made, one per sender SSRC (its streaming thread adds them, run()
  // sums their counts), and the RTX receivers, one per pipeline built. A handful at most: a
  // new one comes only with a new sender or a rebuilt pipeline.
  std::mutex fec_mutex;
  std::vector<GstPtr<GstElement>> fec_decoders;
  std::vector<GstPtr<GstElement>> rtx_receivers;
  void readFecRecovered() {
    std::lock_guard lock(fec_mutex);
    packets_recovered.store(sumOf(fec_decoders, "recovered"), std::memory_order_relaxed);
  }
  std::uint64_t readResent() {
    std::lock_guard lock(fec_mutex);
    return sumOf(rtx_receivers, "num-rtx-assoc-packets");
  }
  // One unsigned counter property summed over `elements` (under fec_mutex).
  static std::uint64_t sumOf(const std::vector<GstPtr<GstElement>>& elements, const char* name) {
    std::uint64_t sum = 0;
    for (const auto& e : elements) {
      guint n = 0;
      g_object_get(e.get(), name, &n, nullptr);
      sum += n;
    }
    return sum;
  }
  std::atomic<std::uint64_t> stalls{0};
  std::atomic<std::uint64_t> key_frame_requests{0};  // ours, not the depayloader's own
  std::atomic<std::int64_t> retries{0};
  std::atomic<core::TimestampNs> last_frame_ns{0};    // capture time (headset clock)
  std::atomic<core::TimestampNs> last_arrival_ns{0};  // when it was delivered

  // Capture time per RTP frame, read from each packet's NTP-64 extension as it enters the
  // depayloader, which also sets the packet's PTS to it (all packets of a frame share it, and
  // the decoded frame keeps it). The depayloader's own meta is taken from whichever packet pushed
  // the frame out, which after a lost or late marker packet is the next frame's.
  struct StampedPts {
    GstClockTime pts = GST_CLOCK_TIME_NONE;
    core::TimestampNs capture_ns = 0;
  };
  std::mutex stamps_mutex;
  std::array<StampedPts, 64> stamps{};
  std::size_t stamps_next = 0;
  void rememberStamp(GstClockTime pts, core::TimestampNs capture_ns) {
    std::lock_guard lock(stamps_mutex);
    const StampedPts& last = stamps[(stamps_next + stamps.size() - 1) % stamps.size()];
    if (last.pts == pts) return;
    stamps[stamps_next] = {pts, capture_ns};
    stamps_next = (stamps_next + 1) % stamps.size();
  }
  bool stampOf(GstClockTime pts, core::TimestampNs& capture_ns) {
    std::lock_guard lock(stamps_mutex);
    for (const StampedPts& st : stamps)
      if (st.pts == pts && pts != GST_CLOCK_TIME_NONE) {
        capture_ns = st.capture_ns;
        return true;
      }
    return false;
  }

  void setState(core::SourceState s, std::string why) {
    std::lock_guard lock(mutex);
    state = s;
    reason = std::move(why);
  }
  core::Status buildPipeline();
  static void linkNewSender(GstElement* rtpbin, GstPad* pad, gpointer self);
  static GstElement* makeFecDecoder(GstElement* rtpbin, guint session, gpointer self);
  static GstElement* makeRtxReceiver(GstElement* rtpbin, guint session, gpointer self);
  // Sends a force-key-unit event upstream from the depayloader: rtpbin turns it into RTCP PLI.
  void requestKeyFrame() {
    GstElement* depay = detail::childByName(pipeline.get(), "depay");
    if (!depay) return;
    GstPad* pad = gst_element_get_static_pad(depay, "sink");
    gst_pad_push_event(pad,
                       gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 0));
    gst_object_unref(pad);
    key_frame_requests.fetch_add(1, std::memory_order_relaxed);
  }
  void run(core::FrameMailbox& out);
  // h264 intra refresh: true for a decoded picture a lost packet may have reached through its
  // references, which is dropped (counted) rather than shown. The decoder drops the picture it
  // concealed; the ones after it reference that one until the refresh has swept the picture,
  // and the wave under way at the loss may have copied the damage into the part it had already
  // refreshed: so two refresh periods (2 x h264_key_interval_frames) from the last loss.
  std::uint64_t losses_seen = 0;
  int damaged_left = 0;
  bool damagedByLoss() {
    if (config.video_codec != VideoCodec::kH264 ||
        config.h264_recovery != H264Recovery::kIntraRefresh)
      return false;
    if (const std::uint64_t lost = packets_lost.load() + packets_lost_silently.load();
        lost != losses_seen) {
      losses_seen = lost;
      damaged_left = 2 * config.h264_key_interval_frames;
    }
    if (damaged_left == 0) return false;
    --damaged_left;
    frames_damaged_dropped.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  // One pulled sample into the mailbox, stamped in this process's clock; false when it carried
  // no usable frame (unmappable, or the clock is not followed yet).
  bool deliver(GstSample* sample, const ClockEstimate& est, core::TimestampNs now_ns,
               GstCaps* ntp_caps, core::StereoFrame& frame, core::FrameMailbox& out);
  // SRT's complaint (refused handshake, node gone), if any, on the HUD and in the log once.
  bool takeSrtComplaint(core::TimestampNs last_arrival_ns);
  void writeTelemetry(core::TimestampNs now_ns, const ClockEstimate& est, bool stalled,
                      core::TimestampNs last_arrival_ns);
  std::int64_t next_sequence = 0;
};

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

// The FEC decoder numbers every packet it passes on in one run, parity included, and a loss it
// could not rebuild leaves no gap in its numbers. With the parity dropped behind it, each parity
// packet would leave a gap the depayloader takes for a loss (for h264: a key frame request per
// frame). So the media packets are numbered again in front of the depayloader, in one run, and
// the packet after each packet-lost event that reaches it is marked DISCONT (the FEC decoder
// may have cleared the jitter buffer's mark, below, after rebuilding an earlier packet).
GstPadProbeReturn renumberMediaPackets(GstPad*, GstPadProbeInfo* info, gpointer numbering) {
  GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
  if (!b) return GST_PAD_PROBE_OK;
  b = gst_buffer_make_writable(b);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  auto& n = *static_cast<DepayNumbering*>(numbering);
  auto& seq = n.next_seq;
  auto& loss_pending = n.loss_pending;
  // The books change only with a gap: a packet-lost event or a rebuild comes for a gap, ahead of
  // the packet after it. So they are read (the FEC decoders' count under its lock) only then.
  const std::uint64_t missing = n.missing ? n.missing->load(std::memory_order_relaxed) : 0;
  if (missing != n.missing_seen && n.announced) {
    n.missing_seen = missing;
    const std::int64_t deficit =
        static_cast<std::int64_t>(missing) -
        static_cast<std::int64_t>(n.announced->load(std::memory_order_relaxed) +
                                  (n.rebuilt ? n.rebuilt() : 0));
    if (deficit > n.deficit_marked) {
      if (n.silent)
        n.silent->fetch_add(static_cast<std::uint64_t>(deficit - n.deficit_marked),
                            std::memory_order_relaxed);
      n.deficit_marked = deficit;
      loss_pending = true;
    }
  }
  if (loss_pending) {
    GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT);
    loss_pending = false;
  }
  if (gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp)) {
    gst_rtp_buffer_set_seq(&rtp, seq++);
    gst_rtp_buffer_unmap(&rtp);
  }
  GST_PAD_PROBE_INFO_DATA(info) = b;
  return GST_PAD_PROBE_OK;
}

// Behind each jitter buffer, in front of the FEC decoder: a packet whose number does not follow
// the one before is marked DISCONT, whether the jitter buffer sent a packet-lost event for the
// gap or dropped packets silently (too late, or beyond its latency). The FEC decoder clears the
// mark when it rebuilt what was missing; otherwise it reaches the depayloader, which then drops
// the broken frame instead of handing a frame with a hole to the decoder.
struct SequenceWatch {
  bool valid = false;
  std::uint16_t last = 0;
  std::atomic<std::uint64_t>* missing = nullptr;  // packets in the gaps (DepayNumbering)
};

GstPadProbeReturn markSequenceGaps(GstPad*, GstPadProbeInfo* info, gpointer watch) {
  GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  if (!b || !gst_rtp_buffer_map(b, GST_MAP_READ, &rtp)) return GST_PAD_PROBE_OK;
  const std::uint16_t seq = gst_rtp_buffer_get_seq(&rtp);
  gst_rtp_buffer_unmap(&rtp);
  auto& w = *static_cast<SequenceWatch*>(watch);
  const bool gap = w.valid && seq != static_cast<std::uint16_t>(w.last + 1);
  if (gap && w.missing) {
    // A jump of thousands is a new numbering, not thousands of losses: one loss then.
    const std::uint16_t skipped = static_cast<std::uint16_t>(seq - w.last - 1);
    w.missing->fetch_add(skipped < 1000 ? skipped : 1, std::memory_order_relaxed);
  }
  w.valid = true;
  w.last = seq;
  if (gap) {
    b = gst_buffer_make_writable(b);
    GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT);
    GST_PAD_PROBE_INFO_DATA(info) = b;
  }
  return GST_PAD_PROBE_OK;
}

// rtpbin's "new-jitterbuffer": one watch per jitter buffer (per sender), owned by its probe.
void watchJitterBuffer(GstElement*, GstElement* jitterbuffer, guint, guint, gpointer missing) {
  GstPad* src = gst_element_get_static_pad(jitterbuffer, "src");
  if (!src) return;
  // With retransmission, ask only for packets a gap shows missing. By default the jitter buffer
  // also asks for the next packet when it is later than the last spacing predicts, which on a
  // link with +-10 ms of jitter asked for 7 (jpeg) to 12 (h264) times as many packets as were
  // lost (resent for nothing: about 1 Mbit/s more for h264) and did not shorten a freeze.
  g_object_set(jitterbuffer, "rtx-next-seqnum", FALSE, nullptr);
  auto watch = std::make_unique<SequenceWatch>();
  watch->missing = static_cast<std::atomic<std::uint64_t>*>(missing);
  gst_pad_add_probe(
      src, GST_PAD_PROBE_TYPE_BUFFER, markSequenceGaps, watch.release(),
      +[](gpointer w) { std::unique_ptr<SequenceWatch>(static_cast<SequenceWatch*>(w)); });
  gst_object_unref(src);
}

GstPadProbeReturn noteLossForDepay(GstPad*, GstPadProbeInfo* info, gpointer numbering) {
  GstEvent* ev = GST_PAD_PROBE_INFO_EVENT(info);
  if (ev && GST_EVENT_TYPE(ev) == GST_EVENT_CUSTOM_DOWNSTREAM &&
      gst_event_has_name(ev, "GstRTPPacketLost"))
    static_cast<DepayNumbering*>(numbering)->loss_pending = true;
  return GST_PAD_PROBE_OK;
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

}  // namespace

namespace {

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

core::Result<std::unique_ptr<NetworkSource>> NetworkSource::open(const NetworkConfig& config,
                                                                 int raw_width_px,
                                                                 int raw_height_px,
                                                                 core::TelemetryStream* telemetry) {
  if (auto st = detail::ensureGstreamer({"rtpbin", "udpsrc", "udpsink", "appsink", "videoconvert",
                                         "rtpvrawdepay", "rtpjpegdepay", "jpegdec", "rtph264depay",
                                         "avdec_h264", "rtpulpfecdec"});
      !st)
    return st.error();
  if (detail::usesRetransmission(config))
    if (auto st = detail::ensureGstreamer({"rtprtxreceive"}); !st) return st.error();
  std::string srt_passphrase;
  if (config.transport == Transport::kSrt) {
    if (auto st = detail::ensureGstreamer({"srtsrc"}); !st) return st.error();
    auto passphrase = detail::srtPassphrase(config);
    if (!passphrase) return passphrase.error();
    srt_passphrase = std::move(*passphrase);
  }
  if (!detail::isNumericAddress(config.node_address))
    return core::Error{"network.node_address = '" + config.node_address +
                       "': not a numeric IP address"};
  std::unique_ptr<NetworkSource> s(new NetworkSource());
  s->impl_ = std::make_unique<Impl>();
  Impl& m = *s->impl_;
  m.config = config;
  m.raw_width_px = raw_width_px;
  m.raw_height_px = raw_height_px;
  m.telemetry = telemetry;
  auto pair = detail::bindRtpAndRtcp(config.headset_address, config.video_port,
                                     config.transport == Transport::kSrt,
                                     "network.headset_address/video_port");
  if (!pair) return pair.error();
  m.video_port = pair->rtp_port;
  m.sockets = std::move(pair->sockets);
  m.srt_passphrase = std::move(srt_passphrase);
  auto clock = NodeClockFollower::start(config.node_address, config.clock_port);
  if (!clock) return clock.error();
  m.clock = std::move(*clock);
  m.name =
      fmt::format("network ({}{} from {})", core::enumName(kVideoCodecNames, config.video_codec),
                  config.transport == Transport::kSrt ? " over SRT" : "", config.node_address);
  return s;
}

NetworkSource::~NetworkSource() {
  stop();
}

const std::string& NetworkSource::name() const {
  return impl_->name;
}

int NetworkSource::videoPort() const {
  return impl_->video_port;
}

core::SourceStatus NetworkSource::status() const {
  core::SourceStatus s;
  {
    std::lock_guard lock(impl_->mutex);
    s.state = impl_->state;
    s.reason = impl_->reason;
  }
  s.detail = hudLine();
  s.frames = static_cast<std::int64_t>(impl_->frames.load());
  s.retries = impl_->retries.load();
  s.last_frame_ns = impl_->last_frame_ns.load();
  return s;
}

NetworkSourceStats NetworkSource::stats() const {
  NetworkSourceStats s;
  s.frames_received = impl_->frames.load();
  s.frames_before_clock = impl_->frames_before_clock.load();
  s.frames_without_time = impl_->frames_without_time.load();
  s.foreign_dropped = impl_->foreign_dropped.load();
  s.packets_lost = impl_->packets_lost.load();
  s.packets_recovered = impl_->packets_recovered.load();
  s.packets_resent = impl_->readResent();
  s.packets_lost_silently = impl_->packets_lost_silently.load();
  s.frames_damaged_dropped = impl_->frames_damaged_dropped.load();
  s.stalls = impl_->stalls.load();
  s.key_frame_requests = impl_->key_frame_requests.load();
  std::lock_guard lock(impl_->mutex);
  s.clock = impl_->clock_estimate;
  return s;
}

std::string NetworkSource::hudLine() const {
  const NetworkSourceStats s = stats();
  const std::string clock =
      s.clock.synchronised
          ? fmt::format("clock offset {:+.3f} ms +- {:.3f} ms", core::nsToMs(s.clock.offset_ns),
                        core::nsToMs(s.clock.uncertainty_ns))
          : std::string("clock not yet followed");
  std::string srt_problem;
  {
    std::lock_guard lock(impl_->mutex);
    srt_problem = impl_->srt_problem;
  }
  return fmt::format("{}{}, {}, {} frames, {} lost, {} foreign dropped, {} stalls{}",
                     core::enumName(kVideoCodecNames, impl_->config.video_codec),
                     impl_->config.transport == Transport::kSrt ? " over SRT" : "", clock,
                     s.frames_received, s.packets_lost, s.foreign_dropped, s.stalls,
                     srt_problem.empty() ? "" : "; " + srt_problem);
}

void NetworkSource::start(core::FrameMailbox& out) {
  Impl& m = *impl_;
  if (m.thread.joinable()) return;
  m.stop.store(false);
  m.setState(core::SourceState::kConnecting, "waiting for the node's clock and first frame");
  m.thread = std::thread([&m, &out] { m.run(out); });
}

void NetworkSource::stop() noexcept {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  m.stop.store(true);
  m.thread.join();
  if (m.pipeline) gst_element_set_state(m.pipeline.get(), GST_STATE_NULL);
  m.pipeline.reset();
  m.setState(core::SourceState::kStopped, {});
}

bool NetworkSource::Impl::deliver(GstSample* sample, const ClockEstimate& est,
                                  core::TimestampNs now_ns, GstCaps* ntp_caps,
                                  core::StereoFrame& frame, core::FrameMailbox& out) {
  GstBuffer* buffer = gst_sample_get_buffer(sample);
  GstVideoInfo info;
  GstVideoFrame vf;
  if (!buffer || !gst_video_info_from_caps(&info, gst_sample_get_caps(sample)) ||
      !gst_video_frame_map(&vf, &info, buffer, GST_MAP_READ))
    return false;
  if (!est.synchronised) {
    frames_before_clock.fetch_add(1, std::memory_order_relaxed);
    gst_video_frame_unmap(&vf);
    return false;
  }
  GstReferenceTimestampMeta* meta = gst_buffer_get_reference_timestamp_meta(buffer, ntp_caps);
  frame.resize(GST_VIDEO_INFO_WIDTH(&info), GST_VIDEO_INFO_HEIGHT(&info), core::PixelFormat::kBgr8);
  const auto* src = static_cast<const std::uint8_t*>(GST_VIDEO_FRAME_PLANE_DATA(&vf, 0));
  const auto src_stride = static_cast<std::size_t>(GST_VIDEO_FRAME_PLANE_STRIDE(&vf, 0));
  for (int y = 0; y < frame.height_px; ++y)
    std::memcpy(frame.row(y), src + static_cast<std::size_t>(y) * src_stride, frame.strideBytes());
  gst_video_frame_unmap(&vf);
  core::TimestampNs node_capture_ns = 0;
  if (stampOf(GST_BUFFER_PTS(buffer), node_capture_ns)) {
    frame.capture_ns = node_capture_ns - est.offset_ns;
  } else if (meta) {
    frame.capture_ns = static_cast<core::TimestampNs>(meta->timestamp) - est.offset_ns;
  } else {
    frames_without_time.fetch_add(1, std::memory_order_relaxed);
    frame.capture_ns = now_ns;
  }
  frame.sequence = next_sequence++;
  const core::TimestampNs capture_ns = frame.capture_ns;
  out.publish(frame);
  frames.fetch_add(1, std::memory_order_relaxed);
  last_frame_ns.store(capture_ns, std::memory_order_relaxed);
  last_arrival_ns.store(now_ns, std::memory_order_relaxed);
  return true;
}

bool NetworkSource::Impl::takeSrtComplaint(core::TimestampNs last_arrival) {
  std::string why = detail::takeSrtWarning(pipeline.get());
  if (why.empty()) return false;
  bool changed = false;
  {
    std::lock_guard lock(mutex);
    changed = why != srt_problem;
    srt_problem = why;
  }
  if (changed) spdlog::error("network source: {}", why);
  setState(core::SourceState::kNoSignal,
           last_arrival == 0 ? why : fmt::format("stream stalled: {}", why));
  return true;
}

void NetworkSource::Impl::writeTelemetry(core::TimestampNs now_ns, const ClockEstimate& est,
                                         bool stalled, core::TimestampNs last_arrival) {
  NetworkRecord r;
  r.time_ns = now_ns;
  r.clock_synced = est.synchronised;
  r.clock_offset_ns = est.offset_ns;
  r.clock_uncertainty_ns = est.uncertainty_ns;
  r.clock_rtt_ns = est.rtt_ns;
  r.frames_received = frames.load();
  r.foreign_dropped = foreign_dropped.load();
  r.packets_lost = packets_lost.load();
  r.stalled = stalled;
  r.last_frame_age_ms = last_arrival == 0 ? -1.0 : core::nsToMs(now_ns - last_arrival);
  telemetry->pushRecord(r);
}

void NetworkSource::Impl::run(core::FrameMailbox& out) {
  if (auto st = buildPipeline(); !st) {
    setState(core::SourceState::kFailed, st.error().message);
    spdlog::error("network source: {}", st.error().message);
    return;
  }
  GstElement* sink = detail::childByName(pipeline.get(), "sink");
  static GstStaticCaps ntp_caps = GST_STATIC_CAPS("timestamp/x-ntp");
  GstCaps* ntp = gst_static_caps_get(&ntp_caps);
  core::StereoFrame frame;
  const core::DurationNs stall_ns = core::msToNs(config.stall_ms);
  core::TimestampNs next_report_ns = 0;
  bool stalled = false;
  bool running = false;
  bool srt_refused = false;  // SRT said why there is no stream (shown until a frame comes)
  core::TimestampNs next_key_request_ns = core::Clock::nowNs() + 250 * core::kNsPerMs;
  while (!stop.load()) {
    GstSample* sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 20 * GST_MSECOND);
    const core::TimestampNs now = core::Clock::nowNs();
    ClockEstimate est = clock->estimate();
    {
      std::lock_guard lock(mutex);
      clock_estimate = est;
    }
    if (sample && !damagedByLoss()) {
      if (deliver(sample, est, now, ntp, frame, out) && (stalled || !running || srt_refused)) {
        stalled = false;
        running = true;
        srt_refused = false;
        {
          std::lock_guard lock(mutex);
          srt_problem.clear();
        }
        setState(core::SourceState::kRunning, {});
      }
    }
    if (sample) gst_sample_unref(sample);
    const core::TimestampNs last = last_arrival_ns.load(std::memory_order_relaxed);
    // No picture for a while (start-up, or a link that came back without a loss being seen):
    // ask the node for a key frame rather than wait for the periodic one.
    if (config.video_codec == VideoCodec::kH264 && (last == 0 || now - last > stall_ns) &&
        now >= next_key_request_ns) {
      next_key_request_ns = now + 250 * core::kNsPerMs;
      requestKeyFrame();
    }
    if (!stalled && last != 0 && now - last > stall_ns) {
      stalled = true;
      stalls.fetch_add(1, std::memory_order_relaxed);
      setState(core::SourceState::kNoSignal,
               fmt::format("stream stalled: no frame for {:.0f} ms", config.stall_ms));
    }
    // SRT warns (and keeps reconnecting) when the node refuses the handshake or vanishes: the
    // last frame stays up.
    if (config.transport == Transport::kSrt && takeSrtComplaint(last)) srt_refused = true;
    if (std::string why = detail::takeBusError(pipeline.get()); !why.empty()) {
      // A decoder or network error: report it, rebuild the pipeline on the same sockets.
      spdlog::warn("network source: {}; restarting the receiver", why);
      setState(core::SourceState::kNoSignal, why);
      gst_element_set_state(pipeline.get(), GST_STATE_NULL);
      pipeline.reset();
      retries.fetch_add(1, std::memory_order_relaxed);
      if (auto st = buildPipeline(); !st) {
        setState(core::SourceState::kFailed, st.error().message);
        break;
      }
      sink = detail::childByName(pipeline.get(), "sink");
    }
    readFecRecovered();
    if (telemetry && now >= next_report_ns) {
      next_report_ns = now + 100 * core::kNsPerMs;
      writeTelemetry(now, est, stalled, last);
    }
  }
  gst_caps_unref(ntp);
}

}  // namespace periscope::network
