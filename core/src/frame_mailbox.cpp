// core/frame_mailbox.cpp — the triple-buffer swap behind FrameMailbox.
#include "core/frame_mailbox.h"

#include <utility>

#include "core/capture_telemetry.h"

namespace periscope::core {

void FrameMailbox::publish(StereoFrame& frame) {
  frame.publish_ns = Clock::nowNs();
  const CaptureRecord record{frame.sequence, frame.capture_ns, frame.publish_ns, 0};
  std::swap(frame, slots_[back_]);  // vectors swap pointers: no allocation, no copy
  // acq_rel: the consumer that takes this slot sees its pixels; we see the slot it gave back.
  const std::uint32_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
  std::uint64_t dropped = dropped_.load(std::memory_order_relaxed);
  if (previous & kFresh) dropped = dropped_.fetch_add(1, std::memory_order_relaxed) + 1;
  back_ = previous & kIndexMask;
  published_.fetch_add(1, std::memory_order_relaxed);
  if (telemetry_) {
    CaptureRecord r = record;
    r.dropped_count = dropped;
    telemetry_->pushRecord(r);
  }
}

bool FrameMailbox::takeNewest(StereoFrame& out) {
  // Only the producer changes middle_ besides us, and it only ever sets kFresh, so a fresh slot
  // seen here is still there (or a newer one) at the exchange.
  if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
  const std::uint32_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
  front_ = previous & kIndexMask;
  std::swap(out, slots_[front_]);
  taken_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

}  // namespace periscope::core
