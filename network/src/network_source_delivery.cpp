// network/src/network_source_delivery.cpp — the delivery thread: decoded frames into the mailbox
// with capture times in the headset's clock, stalls and key frame requests, SRT's complaints,
// pipeline restarts, and network.csv.
#include <fmt/format.h>
#include <gst/app/gstappsink.h>
#include <spdlog/spdlog.h>

#include <cstring>

#include "network/network_telemetry.h"
#include "network/src/gst_support.h"
#include "network/src/network_source_impl.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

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
