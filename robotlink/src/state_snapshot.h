// robotlink/src/state_snapshot.h — one writer thread publishes a small state struct; any number of
// reader threads copy the newest one without locking (a sequence lock over atomic words).
//
// publish() never blocks; read() never blocks the writer and retries only while a publish is
// in progress (a few hundred nanoseconds). Every shared access is an atomic, so the type is
// race-free under the C++ memory model (and ThreadSanitizer agrees). T must be safe to copy
// bytewise and own nothing (numbers, fixed-size Eigen values, enums, std::array of those).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <thread>
#include <type_traits>

namespace periscope::robotlink {

template <class T>
class StateSnapshot {
  static_assert(std::is_trivially_destructible_v<T>, "StateSnapshot: T must own nothing");
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  explicit StateSnapshot(const T& initial = T{}) { publish(initial); }

  // The writer thread only.
  void publish(const T& value) {
    std::array<std::uint64_t, kWords> buf{};
    std::memcpy(static_cast<void*>(buf.data()), static_cast<const void*>(&value), sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: a publish is in progress
    // Release on each word (no fences, which ThreadSanitizer cannot model): a reader that sees
    // any new word also sees the odd seq above, and retries.
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(buf[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Any thread.
  T read() const {
    std::array<std::uint64_t, kWords> buf{};
    for (;;) {
      const std::uint64_t before = seq_.load(std::memory_order_acquire);
      if ((before & 1u) == 0) {
        for (std::size_t i = 0; i < kWords; ++i) buf[i] = words_[i].load(std::memory_order_acquire);
        if (seq_.load(std::memory_order_relaxed) == before) break;
      }
      std::this_thread::yield();  // the writer was preempted mid-publish: let it finish
    }
    T out;
    std::memcpy(static_cast<void*>(&out), static_cast<const void*>(buf.data()), sizeof(T));
    return out;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace periscope::robotlink
