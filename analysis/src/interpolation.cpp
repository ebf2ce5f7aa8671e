// analysis/src/interpolation.cpp — eq. 3 on uneven time stamps, by a single forward sweep.
#include "analysis/src/interpolation.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace periscope::analysis {

core::Result<std::vector<double>> interpolateLinear(std::span<const double> time_s,
                                                    std::span<const double> value,
                                                    std::span<const double> query_s) {
  if (time_s.size() != value.size())
    return core::Error{"interpolation: " + std::to_string(time_s.size()) + " times but " +
                       std::to_string(value.size()) + " values"};
  if (time_s.size() < 2) return core::Error{"interpolation: needs at least two samples"};
  for (std::size_t i = 1; i < time_s.size(); ++i)
    if (!(time_s[i] > time_s[i - 1]))
      return core::Error{"interpolation: sample times are not strictly increasing at sample " +
                         std::to_string(i)};
  std::vector<double> out;
  out.reserve(query_s.size());
  std::size_t k = 0;  // time_s[k] <= t < time_s[k + 1] for the current query
  for (double t : query_s) {
    if (!(t >= time_s.front() && t <= time_s.back()))
      return core::Error{"interpolation: query time " + std::to_string(t) +
                         " s is outside the samples' span [" + std::to_string(time_s.front()) +
                         ", " + std::to_string(time_s.back()) + "] s"};
    // Queries are usually increasing: walk forward; otherwise search from scratch.
    if (t < time_s[k]) k = 0;
    while (k + 2 < time_s.size() && time_s[k + 1] <= t) ++k;
    const double t1 = time_s[k], t2 = time_s[k + 1];
    const double y1 = value[k], y2 = value[k + 1];
    out.push_back(y1 + (t - t1) * (y2 - y1) / (t2 - t1));
  }
  return out;
}

core::Result<std::vector<core::Pose>> interpolatePoses(
    std::span<const core::Pose> poses, std::span<const core::TimestampNs> times_ns) {
  if (poses.size() < 2) return core::Error{"pose interpolation: needs at least two poses"};
  std::vector<core::Pose> out;
  out.reserve(times_ns.size());
  std::size_t k = 0;
  for (core::TimestampNs t : times_ns) {
    if (t < poses.front().time_ns || t > poses.back().time_ns)
      return core::Error{"pose interpolation: time " + std::to_string(t) +
                         " ns is outside the poses' span"};
    if (t < poses[k].time_ns) k = 0;
    while (k + 2 < poses.size() && poses[k + 1].time_ns <= t) ++k;
    const core::Pose& a = poses[k];
    const core::Pose& b = poses[k + 1];
    if (b.time_ns <= a.time_ns)
      return core::Error{"pose interpolation: times are not strictly increasing at pose " +
                         std::to_string(k + 1)};
    const double f =
        static_cast<double>(t - a.time_ns) / static_cast<double>(b.time_ns - a.time_ns);
    core::Pose p = core::interpolate(a, b, f);
    p.time_ns = t;
    out.push_back(p);
  }
  return out;
}

std::vector<double> overlappingTimes(std::span<const double> reference_s,
                                     std::span<const double> follower_s) {
  std::vector<double> out;
  if (follower_s.empty()) return out;
  const double lo = follower_s.front(), hi = follower_s.back();
  for (double t : reference_s)
    if (t >= lo && t <= hi) out.push_back(t);
  return out;
}

core::Result<PoseTrace> resampleTrace(const PoseTrace& trace, std::span<const double> query_s) {
  PoseTrace out;
  out.name = trace.name;
  out.time_s.assign(query_s.begin(), query_s.end());
  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    auto v = interpolateLinear(trace.time_s, trace.axis[i], query_s);
    if (!v) return core::Error{trace.name + ": " + v.error().message};
    out.axis[i] = std::move(*v);
  }
  return out;
}

std::vector<double> uniformTimes(double start_s, double end_s, double rate_hz) {
  std::vector<double> out;
  if (!(end_s >= start_s) || !(rate_hz > 0.0)) return out;
  const auto count = static_cast<std::size_t>(std::floor((end_s - start_s) * rate_hz)) + 1;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i)
    out.push_back(std::min(end_s, start_s + static_cast<double>(i) / rate_hz));
  return out;
}

}  // namespace periscope::analysis
