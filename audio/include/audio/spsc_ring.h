// audio/spsc_ring.h — single-producer single-consumer ring of interleaved stereo float frames.
//
// Threads: write() from exactly one thread (the input callback), read()/discard() from exactly
// one other (the output callback); fill() from either. Wait-free, no allocation after
// construction. Capacity is rounded up to a power of two frames.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstring>
#include <memory>

namespace periscope::audio {

class SpscFrameRing {
 public:
  explicit SpscFrameRing(std::size_t capacity_frames) {
    std::size_t cap = 2;
    while (cap < capacity_frames) cap <<= 1;
    mask_ = cap - 1;
    data_ = std::make_unique<float[]>(cap * kSlot);
  }
  std::size_t capacityFrames() const { return mask_ + 1; }
  std::size_t fill() const {
    return write_.load(std::memory_order_acquire) - read_.load(std::memory_order_acquire);
  }

  // Producer. Copies up to `frames`; returns how many fitted (the rest is the caller's overrun).
  std::size_t write(const float* in, std::size_t frames) {
    const std::size_t w = write_.load(std::memory_order_relaxed);
    const std::size_t r = read_.load(std::memory_order_acquire);
    const std::size_t n = std::min(frames, capacityFrames() - (w - r));
    copyIn(in, n, w);
    write_.store(w + n, std::memory_order_release);
    return n;
  }
  // Consumer. Copies up to `frames`; returns how many were there.
  std::size_t read(float* out, std::size_t frames) {
    const std::size_t r = read_.load(std::memory_order_relaxed);
    const std::size_t w = write_.load(std::memory_order_acquire);
    const std::size_t n = std::min(frames, w - r);
    copyOut(out, n, r);
    read_.store(r + n, std::memory_order_release);
    return n;
  }
  // Consumer. Drops up to `frames` of the oldest frames (a resync); returns how many.
  std::size_t discard(std::size_t frames) {
    const std::size_t r = read_.load(std::memory_order_relaxed);
    const std::size_t w = write_.load(std::memory_order_acquire);
    const std::size_t n = std::min(frames, w - r);
    read_.store(r + n, std::memory_order_release);
    return n;
  }

 private:
  static constexpr std::size_t kSlot = 2;  // floats per frame
  // The ring span [pos, pos + n) as up to two contiguous pieces: (start, first) then (0, n -
  // first).
  std::size_t firstPiece(std::size_t n, std::size_t pos) const {
    return std::min(n, capacityFrames() - (pos & mask_));
  }
  void copyIn(const float* p, std::size_t n, std::size_t pos) {
    const std::size_t first = firstPiece(n, pos);
    std::memcpy(&data_[(pos & mask_) * kSlot], p, first * kSlot * sizeof(float));
    std::memcpy(&data_[0], p + first * kSlot, (n - first) * kSlot * sizeof(float));
  }
  void copyOut(float* p, std::size_t n, std::size_t pos) const {
    const std::size_t first = firstPiece(n, pos);
    std::memcpy(p, &data_[(pos & mask_) * kSlot], first * kSlot * sizeof(float));
    std::memcpy(p + first * kSlot, &data_[0], (n - first) * kSlot * sizeof(float));
  }

  std::unique_ptr<float[]> data_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> write_{0};
  alignas(64) std::atomic<std::size_t> read_{0};
};

}  // namespace periscope::audio
