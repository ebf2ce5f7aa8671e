// core/pose_history.h — recent timestamped poses from one writer, read at any time by others.
//
// The robot link writes each feedback pose (camera pose in the base frame) as it arrives; the
// render thread asks "where was the camera at this frame's capture time?" and gets the pose
// interpolated between the two samples around that time. One writer thread; any number of
// reader threads. Neither side blocks, locks or allocates: each slot is a seqlock whose fields
// are relaxed atomics, so a reader that overlaps a write simply retries that slot.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/pose.h"

namespace periscope::core {

class PoseHistory {
 public:
  // Keeps the newest `capacity` samples (at least 2), all of them readable while the writer
  // overwrites the one before them.
  explicit PoseHistory(std::size_t capacity = 1024);

  // Writer thread only. Times must not go backwards (a sample older than the newest is ignored
  // and counted).
  void push(const Pose& pose);

  // Any thread. The pose at `time_ns`, interpolated (slerp) between the samples around it.
  // Before the oldest kept sample: nullopt. After the newest: the newest, if it is no older
  // than `max_extrapolation_ns`, else nullopt (the feedback is stale); 0 means never past the
  // newest sample's time.
  std::optional<Pose> at(TimestampNs time_ns, DurationNs max_extrapolation_ns = 50'000'000) const;
  std::optional<Pose> newest() const;

  std::uint64_t pushedCount() const { return count_.load(std::memory_order_acquire); }
  std::size_t capacity() const { return capacity_; }
  std::size_t size() const;  // samples kept: min(pushedCount(), capacity())
  std::uint64_t ignoredCount() const { return ignored_.load(std::memory_order_relaxed); }

 private:
  struct Slot {
    std::atomic<std::uint64_t> seq{0};
    std::atomic<std::uint64_t> index{UINT64_MAX};  // which sample the slot holds
    std::atomic<std::int64_t> time_ns{0};
    std::atomic<double> v[7];  // x, y, z mm; qw, qx, qy, qz
  };
  bool read(std::uint64_t index, Pose& out) const;  // false if overwritten meanwhile

  std::unique_ptr<Slot[]> slots_;  // capacity_ + 1: the spare is the one being overwritten
  std::size_t capacity_;
  std::atomic<std::uint64_t> count_{0};  // samples pushed; slot of sample i is i % capacity
  std::atomic<std::uint64_t> ignored_{0};
  TimestampNs last_time_ns_ = INT64_MIN;  // writer only
};

}  // namespace periscope::core
