// core/frame_mailbox.h — latest-frame handoff from a capture thread to the render thread.
//
// A triple buffer: the producer fills a frame of its own, publish() swaps that buffer into the
// mailbox; the consumer's takeNewest() swaps the newest published buffer out. Only buffer
// pointers move (std::vector swaps), so once every buffer has reached its largest size nothing
// allocates. A frame published while an earlier one is still untaken replaces it; the earlier
// one is counted as dropped. Neither side ever blocks or locks.
//
// Threads: one producer and one consumer at a time (any threads, but not two producers at once:
// a camera source and the simulated cell's virtual camera never publish together).
// Lifetime: the mailbox must outlive every source started on it.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "core/stereo_frame.h"
#include "core/telemetry.h"

namespace periscope::core {

class FrameMailbox {
 public:
  FrameMailbox() = default;
  FrameMailbox(const FrameMailbox&) = delete;
  FrameMailbox& operator=(const FrameMailbox&) = delete;

  // Set-up only, before any producer starts: one `capture.csv` row per published frame
  // (CaptureRecord, capture_telemetry.h). nullptr turns it off.
  void setTelemetry(TelemetryStream* stream) { telemetry_ = stream; }

  // Producer. Stamps frame.publish_ns, hands the frame to the mailbox and gives back in `frame`
  // a spare buffer with stale contents (call resize() before refilling it). Never blocks.
  void publish(StereoFrame& frame);

  // Consumer. If a frame newer than the last one taken is waiting, swaps it into `out` (whose
  // old buffer becomes the mailbox's spare) and returns true; otherwise leaves `out` alone.
  bool takeNewest(StereoFrame& out);

  // Any thread; counters since construction.
  std::uint64_t publishedCount() const { return published_.load(std::memory_order_relaxed); }
  std::uint64_t takenCount() const { return taken_.load(std::memory_order_relaxed); }
  std::uint64_t droppedCount() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint32_t kFresh = 4;  // set in middle_ while it holds an untaken frame
  static constexpr std::uint32_t kIndexMask = 3;

  std::array<StereoFrame, 3> slots_;
  std::uint32_t back_ = 0;   // producer's slot
  std::uint32_t front_ = 1;  // consumer's slot
  alignas(64) std::atomic<std::uint32_t> middle_{2};
  alignas(64) std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> taken_{0};
  std::atomic<std::uint64_t> dropped_{0};
  TelemetryStream* telemetry_ = nullptr;
};

}  // namespace periscope::core
