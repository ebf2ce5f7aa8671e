// network/src/loss_books.h — the network source's books on lost packets, kept by pad probes
// and rtpbin callbacks on GStreamer's streaming threads: the gaps behind each jitter buffer, the
// packet-lost events, and the media packets numbered again in front of the depayloader (with
// DISCONT where a loss went unannounced). The counters they write are the source's atomics.
#pragma once

#include <gst/gst.h>

#include <atomic>
#include <cstdint>
#include <functional>

namespace periscope::network {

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

// The FEC decoder numbers every packet it passes on in one run, parity included, and a loss it
// could not rebuild leaves no gap in its numbers. With the parity dropped behind it, each parity
// packet would leave a gap the depayloader takes for a loss (for h264: a key frame request per
// frame). So the media packets are numbered again in front of the depayloader, in one run, and
// the packet after each packet-lost event that reaches it is marked DISCONT (the FEC decoder
// may have cleared the jitter buffer's mark, see watchJitterBuffer, after rebuilding an earlier
// packet).
GstPadProbeReturn renumberMediaPackets(GstPad*, GstPadProbeInfo* info, gpointer numbering);
// rtpbin's "new-jitterbuffer": one watch per jitter buffer (per sender), owned by its probe.
void watchJitterBuffer(GstElement*, GstElement* jitterbuffer, guint, guint, gpointer missing);
// A packet-lost event on its way to the depayloader: the next packet is marked DISCONT.
GstPadProbeReturn noteLossForDepay(GstPad*, GstPadProbeInfo* info, gpointer numbering);

}  // namespace periscope::network
