// core/latest_value.h — newest-value handoff from one producer thread to one consumer.
//
// A triple buffer: publish() and take() never block, lock or allocate, and the consumer always
// gets the newest value published before its take(); older ones are overwritten (latest-only,
// never a backlog). Exactly one producer thread and one consumer thread. T must be copyable.
// A T that owns memory (a vector inside) copies without allocating only into a slot that already
// holds one of its size: construct with `initial` so all three slots do from the start, instead
// of each slot's first fill allocating whenever the consumer happens to free it.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace periscope::core {

template <class T>
class LatestValue {
 public:
  LatestValue() = default;
  // Every slot starts as `initial` (nothing is published yet: take() returns false).
  explicit LatestValue(const T& initial) : buffers_{initial, initial, initial} {}

  // Producer thread only.
  void publish(const T& value) {
    buffers_[back_] = value;
    back_ = static_cast<std::uint8_t>(
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel) &
        kIndex);
  }
  // Consumer thread only. Copies the newest value into `out` and returns true if one was
  // published since the last take(); returns false and leaves `out` alone otherwise.
  bool take(T& out) {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    front_ =
        static_cast<std::uint8_t>(middle_.exchange(front_, std::memory_order_acq_rel) & kIndex);
    out = buffers_[front_];
    return true;
  }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  std::array<T, 3> buffers_{};
  std::uint8_t back_ = 0;                // producer's slot
  std::atomic<std::uint8_t> middle_{1};  // shared slot index | kFresh
  std::uint8_t front_ = 2;               // consumer's slot
};

}  // namespace periscope::core
