// network/src/raw_frame_guard.h — raw video (RFC 4175) over RTP: no frame with a hole is shown.
//
// rtpvrawdepay pushes whatever arrived of a frame: it ignores DISCONT, and when a frame's marker
// packet is lost it flushes the part it has as soon as the next frame starts, with the missing
// lines left as the pool buffer held them (an older picture). The guard counts each frame's pixel
// bytes in front of the depayloader and, behind it, drops any frame that came short.
//
// Threads: both probes run on the depayloader's streaming thread (it pushes a frame from inside
// the chain call of the packet that completes or ends it), so the guard's state has no lock; the
// dropped counter is read from anywhere.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

// GStreamer's element, declared as gst/gst.h does (users of this header need no GStreamer flags).
struct _GstElement;
typedef struct _GstElement GstElement;

namespace periscope::network::detail {

class RawFrameGuard {
 public:
  // frame_bytes: one whole frame's pixel bytes as sent (width x height x 3 for BGR).
  // dropped: counts the frames not shown; must outlive the pipeline.
  RawFrameGuard(std::size_t frame_bytes, std::atomic<std::uint64_t>* dropped);

  // Puts the counting probe on `depay`'s sink pad and the verdict probe on its source pad; the
  // probes share ownership of the guard, so it lives as long as the pipeline's pads.
  static void attach(GstElement* depay, std::size_t frame_bytes,
                     std::atomic<std::uint64_t>* dropped);

  // One RTP packet in front of the depayloader (its timestamp, marker and payload).
  void notePacket(std::uint32_t rtp_timestamp, bool marker, const std::uint8_t* payload,
                  std::size_t payload_bytes);
  // One frame out of the depayloader: true to show it, false (counted) to drop it.
  bool admitFrame();
  // A flush: the depayloader starts over, and so does the guard.
  void reset();

 private:
  void endFrame();

  const std::size_t frame_bytes_;
  std::atomic<std::uint64_t>* const dropped_;
  bool assembling_ = false;
  std::uint32_t rtp_timestamp_ = 0;
  std::size_t bytes_ = 0;
  // Whole or not, for the frames the depayloader is about to push: one packet ends at most two
  // (the one it flushes, and itself at its marker), and both come out in that packet's chain
  // call, so a few slots always suffice; should the books ever run ahead of the frames anyway,
  // the oldest verdicts are forgotten, not the memory grown.
  std::array<bool, 4> verdicts_{};
  std::size_t verdicts_begin_ = 0, verdicts_count_ = 0;
};

// The pixel bytes one RFC 4175 payload carries (its line headers' lengths), as the depayloader
// reads them; nullopt for a payload it refuses (too short for its headers, a line that is not
// whole pixels), which it leaves without acting on its marker.
std::optional<std::size_t> rawPayloadPixelBytes(const std::uint8_t* payload,
                                                std::size_t payload_bytes,
                                                std::size_t pgroup_bytes);

}  // namespace periscope::network::detail
