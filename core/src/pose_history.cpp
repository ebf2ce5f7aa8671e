// core/pose_history.cpp — seqlock ring of poses with interpolated look-up.
#include "core/pose_history.h"

namespace periscope::core {

PoseHistory::PoseHistory(std::size_t capacity)
    : slots_(std::make_unique<Slot[]>((capacity < 2 ? 2 : capacity) + 1)),
      capacity_(capacity < 2 ? 2 : capacity) {}

std::size_t PoseHistory::size() const {
  const std::uint64_t n = count_.load(std::memory_order_acquire);
  return n < capacity_ ? static_cast<std::size_t>(n) : capacity_;
}

void PoseHistory::push(const Pose& p) {
  if (p.time_ns < last_time_ns_) {
    ignored_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  last_time_ns_ = p.time_ns;
  const std::uint64_t i = count_.load(std::memory_order_relaxed);
  Slot& s = slots_[i % (capacity_ + 1)];
  const std::uint64_t seq = s.seq.load(std::memory_order_relaxed);
  s.seq.store(seq + 1, std::memory_order_relaxed);  // odd: write in progress
  std::atomic_thread_fence(std::memory_order_release);
  s.index.store(i, std::memory_order_relaxed);
  s.time_ns.store(p.time_ns, std::memory_order_relaxed);
  const double vals[7] = {p.position_mm.x(), p.position_mm.y(), p.position_mm.z(),
                          p.orientation.w(), p.orientation.x(), p.orientation.y(),
                          p.orientation.z()};
  for (int k = 0; k < 7; ++k) s.v[k].store(vals[k], std::memory_order_relaxed);
  s.seq.store(seq + 2, std::memory_order_release);
  count_.store(i + 1, std::memory_order_release);
}

bool PoseHistory::read(std::uint64_t index, Pose& out) const {
  const Slot& s = slots_[index % (capacity_ + 1)];
  for (int attempt = 0; attempt < 4; ++attempt) {
    const std::uint64_t before = s.seq.load(std::memory_order_acquire);
    if (before & 1) continue;
    double v[7];
    const std::uint64_t held = s.index.load(std::memory_order_relaxed);
    const std::int64_t t = s.time_ns.load(std::memory_order_relaxed);
    for (int k = 0; k < 7; ++k) v[k] = s.v[k].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (s.seq.load(std::memory_order_relaxed) != before) continue;
    // The slot may already hold a newer lap's sample: only accept sample `index` itself.
    if (held != index) return false;
    out.time_ns = t;
    out.position_mm = Eigen::Vector3d(v[0], v[1], v[2]);
    out.orientation = Eigen::Quaterniond(v[3], v[4], v[5], v[6]);
    return true;
  }
  return false;
}

std::optional<Pose> PoseHistory::newest() const {
  const std::uint64_t n = count_.load(std::memory_order_acquire);
  Pose p;
  if (n == 0 || !read(n - 1, p)) return std::nullopt;
  return p;
}

std::optional<Pose> PoseHistory::at(TimestampNs t, DurationNs max_extrapolation_ns) const {
  const std::uint64_t n = count_.load(std::memory_order_acquire);
  if (n == 0) return std::nullopt;
  Pose hi;
  if (!read(n - 1, hi)) return std::nullopt;
  if (t >= hi.time_ns) {
    if (t - hi.time_ns > max_extrapolation_ns) return std::nullopt;
    return hi;
  }
  // Walk back (newest first: the render thread asks about the last ~100 ms).
  const std::uint64_t oldest = n > capacity_ ? n - capacity_ : 0;  // the spare slot is margin
  for (std::uint64_t i = n - 1; i > oldest; --i) {
    Pose lo;
    if (!read(i - 1, lo)) return std::nullopt;
    if (lo.time_ns <= t) {
      const double span = double(hi.time_ns - lo.time_ns);
      const double u = span > 0 ? double(t - lo.time_ns) / span : 0.0;
      Pose p = interpolate(lo, hi, u);
      p.time_ns = t;
      return p;
    }
    hi = lo;
  }
  return std::nullopt;
}

}  // namespace periscope::core
