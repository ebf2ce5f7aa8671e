// robotlink/pose_history.h — the robot's recent measured poses, to ask "where was the camera
// at time t" (a frame's capture time) from EGM feedback.
//
// A fixed ring filled at construction: push() and at() never allocate. Single thread (the run
// loop pushes what EgmSensorServer::takeFeedback() gives and queries at capture times).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "core/pose.h"

namespace periscope::robotlink {

class PoseHistory {
 public:
  explicit PoseHistory(std::size_t capacity = 256) : ring_(capacity < 2 ? 2 : capacity) {}

  // Poses must come in increasing time_ns; an older or equal one is ignored.
  void push(const core::Pose& p) {
    if (count_ > 0 && p.time_ns <= newest().time_ns) return;
    ring_[(first_ + count_) % ring_.size()] = p;
    if (count_ < ring_.size())
      ++count_;
    else
      first_ = (first_ + 1) % ring_.size();
  }

  // The pose at `time_ns`, interpolated between the two samples around it (slerp); nullopt
  // before the oldest or after the newest sample (no extrapolation).
  std::optional<core::Pose> at(core::TimestampNs time_ns) const {
    if (count_ == 0 || time_ns < get(0).time_ns || time_ns > newest().time_ns) return std::nullopt;
    std::size_t lo = 0, hi = count_ - 1;  // binary search: get(lo).t <= t <= get(hi).t
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (get(mid).time_ns <= time_ns ? lo : hi) = mid;
    }
    const core::Pose& a = get(lo);
    const core::Pose& b = get(hi);
    if (b.time_ns == a.time_ns) return a;
    const double t =
        static_cast<double>(time_ns - a.time_ns) / static_cast<double>(b.time_ns - a.time_ns);
    core::Pose p = core::interpolate(a, b, t);
    p.time_ns = time_ns;
    return p;
  }

  std::size_t size() const { return count_; }

 private:
  const core::Pose& get(std::size_t i) const { return ring_[(first_ + i) % ring_.size()]; }
  const core::Pose& newest() const { return get(count_ - 1); }
  std::vector<core::Pose> ring_;
  std::size_t first_ = 0;
  std::size_t count_ = 0;
};

}  // namespace periscope::robotlink
