// network/src/raw_frame_guard.cpp — counts raw frames' bytes in, drops short frames out.
#include "network/src/raw_frame_guard.h"

#include <gst/gst.h>
#include <gst/rtp/gstrtpbuffer.h>

#include <algorithm>

namespace periscope::network::detail {
namespace {

constexpr std::size_t kPgroupBytes = 3;  // BGR/RGB: one pixel a group

using Holder = std::shared_ptr<RawFrameGuard>;

GstPadProbeReturn countPacket(GstPad*, GstPadProbeInfo* info, gpointer user) {
  auto& guard = **static_cast<Holder*>(user);
  if (info->type & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    if (GST_EVENT_TYPE(GST_PAD_PROBE_INFO_EVENT(info)) == GST_EVENT_FLUSH_STOP) guard.reset();
    return GST_PAD_PROBE_OK;
  }
  GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  if (!b || !gst_rtp_buffer_map(b, GST_MAP_READ, &rtp)) return GST_PAD_PROBE_OK;
  guard.notePacket(gst_rtp_buffer_get_timestamp(&rtp), gst_rtp_buffer_get_marker(&rtp),
                   static_cast<const std::uint8_t*>(gst_rtp_buffer_get_payload(&rtp)),
                   gst_rtp_buffer_get_payload_len(&rtp));
  gst_rtp_buffer_unmap(&rtp);
  return GST_PAD_PROBE_OK;
}

GstPadProbeReturn judgeFrame(GstPad*, GstPadProbeInfo*, gpointer user) {
  return (*static_cast<Holder*>(user))->admitFrame() ? GST_PAD_PROBE_OK : GST_PAD_PROBE_DROP;
}

void releaseHolder(gpointer user) {
  delete static_cast<Holder*>(user);
}

}  // namespace

RawFrameGuard::RawFrameGuard(std::size_t frame_bytes, std::atomic<std::uint64_t>* dropped)
    : frame_bytes_(frame_bytes), dropped_(dropped) {}

void RawFrameGuard::attach(GstElement* depay, std::size_t frame_bytes,
                           std::atomic<std::uint64_t>* dropped) {
  auto guard = std::make_shared<RawFrameGuard>(frame_bytes, dropped);
  GstPad* sink = gst_element_get_static_pad(depay, "sink");
  gst_pad_add_probe(
      sink,
      static_cast<GstPadProbeType>(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM),
      countPacket, new Holder(guard), releaseHolder);
  gst_object_unref(sink);
  GstPad* src = gst_element_get_static_pad(depay, "src");
  gst_pad_add_probe(src, GST_PAD_PROBE_TYPE_BUFFER, judgeFrame, new Holder(guard), releaseHolder);
  gst_object_unref(src);
}

void RawFrameGuard::notePacket(std::uint32_t rtp_timestamp, bool marker,
                               const std::uint8_t* payload, std::size_t payload_bytes) {
  // The depayloader's own rule: a packet of another timestamp flushes the frame it holds.
  if (assembling_ && rtp_timestamp != rtp_timestamp_) endFrame();
  if (!assembling_) {
    assembling_ = true;
    rtp_timestamp_ = rtp_timestamp;
    bytes_ = 0;
  }
  const auto bytes = rawPayloadPixelBytes(payload, payload_bytes, kPgroupBytes);
  if (!bytes) return;  // refused: its marker ends nothing
  bytes_ += *bytes;
  if (marker) endFrame();
}

void RawFrameGuard::endFrame() {
  if (verdicts_count_ == verdicts_.size()) {  // the oldest was never pushed: forget it
    verdicts_begin_ = (verdicts_begin_ + 1) % verdicts_.size();
    --verdicts_count_;
  }
  verdicts_[(verdicts_begin_ + verdicts_count_++) % verdicts_.size()] = bytes_ >= frame_bytes_;
  assembling_ = false;
}

bool RawFrameGuard::admitFrame() {
  if (verdicts_count_ == 0) return true;  // a frame the books did not see begin: not judged
  const bool whole = verdicts_[verdicts_begin_];
  verdicts_begin_ = (verdicts_begin_ + 1) % verdicts_.size();
  --verdicts_count_;
  if (!whole) dropped_->fetch_add(1, std::memory_order_relaxed);
  return whole;
}

void RawFrameGuard::reset() {
  assembling_ = false;
  verdicts_count_ = 0;
}

std::optional<std::size_t> rawPayloadPixelBytes(const std::uint8_t* payload,
                                                std::size_t payload_bytes,
                                                std::size_t pgroup_bytes) {
  // Extended sequence number (2 bytes), then 6-byte line headers (length, F|line, C|offset)
  // while C is set, then the lines' pixels.
  if (!payload || payload_bytes < 2 + 6) return std::nullopt;
  const std::uint8_t* header = payload + 2;
  std::size_t left = payload_bytes - 2;
  std::size_t headers = 0;
  for (bool more = true; more; ++headers) {
    if (left < 6) return std::nullopt;
    more = (header[headers * 6 + 4] & 0x80) != 0;
    left -= 6;
  }
  std::size_t bytes = 0;
  for (std::size_t i = 0; i < headers && left > 0; ++i) {
    const std::size_t length = (std::size_t{header[i * 6]} << 8) | header[i * 6 + 1];
    if (length % pgroup_bytes != 0) return std::nullopt;  // the depayloader gives up on it
    const std::size_t used = std::min(length, left);
    bytes += used;
    left -= used;
  }
  return bytes;
}

}  // namespace periscope::network::detail
