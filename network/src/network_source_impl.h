// network/src/network_source_impl.h — what the network source's files share: its state
// (NetworkSource::Impl: sockets, pipeline, clock follower, counters, capture-time stamps, the
// delivery thread). Its member functions live by responsibility:
//
//   network_source.cpp           open, start and stop (the public face)
//   network_source_status.cpp    status, stats and the HUD line, from any thread
//   network_source_pipeline.cpp  the receiving pipeline: rtpbin, RTX, FEC, depayloader, decoder
//   network_source_delivery.cpp  the delivery thread: frames into the mailbox, stalls, SRT
//                                complaints, restarts, network.csv
//   loss_books.h                 lost-packet books kept on GStreamer's streaming threads
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/frame_mailbox.h"
#include "core/stereo_frame.h"
#include "core/telemetry.h"
#include "network/network_config.h"
#include "network/network_source.h"
#include "network/shared_clock.h"
#include "network/src/gst_support.h"
#include "network/src/loss_books.h"

namespace periscope::network {

using detail::GstPtr;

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

}  // namespace periscope::network
