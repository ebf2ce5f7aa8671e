// network/src/loss_books.cpp — pad probes that count and mark lost packets.
#include "network/src/loss_books.h"

#include <gst/rtp/gstrtpbuffer.h>

#include <memory>

namespace periscope::network {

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

namespace {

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

}  // namespace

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

}  // namespace periscope::network
