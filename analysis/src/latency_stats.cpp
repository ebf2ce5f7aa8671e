// analysis/src/latency_stats.cpp — percentiles, late and skipped frames.
#include "analysis/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/clock.h"

namespace periscope::analysis {

double quantileSorted(std::span<const double> sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + f * (sorted[i + 1] - sorted[i]);
}

Distribution makeDistribution(std::string name, std::string unit, std::vector<double> samples) {
  Distribution d;
  d.name = std::move(name);
  d.unit = std::move(unit);
  std::erase_if(samples, [](double v) { return !std::isfinite(v); });
  std::sort(samples.begin(), samples.end());
  d.samples = std::move(samples);
  if (!d.samples.empty()) {
    d.p50 = quantileSorted(d.samples, 0.50);
    d.p95 = quantileSorted(d.samples, 0.95);
    d.p99 = quantileSorted(d.samples, 0.99);
    d.max = d.samples.back();
    d.mean = std::accumulate(d.samples.begin(), d.samples.end(), 0.0) /
             static_cast<double>(d.samples.size());
  }
  return d;
}

FrameStats frameStats(const FramesLog& f) {
  FrameStats s;
  s.frame_count = f.swap_ns.size();
  std::vector<double> frame_ms, mtp_ms, g2g_ms;
  for (std::size_t i = 0; i < f.swap_ns.size(); ++i) {
    if (i > 0) frame_ms.push_back(core::nsToMs(f.swap_ns[i] - f.swap_ns[i - 1]));
    // 0: no head sample / no camera frame behind this frame yet (the first frames of a run).
    if (f.pose_sample_ns[i] != 0)
      mtp_ms.push_back(core::nsToMs(f.swap_ns[i] - f.pose_sample_ns[i]));
    if (f.capture_ns[i] != 0) g2g_ms.push_back(core::nsToMs(f.swap_ns[i] - f.capture_ns[i]));
    if (f.missed_vsync[i]) ++s.late_frames;
  }
  s.stages.push_back(makeDistribution("upload", "ms", f.upload_ms));
  s.stages.push_back(makeDistribution("draw", "ms", f.draw_ms));
  s.stages.push_back(makeDistribution("gpu", "ms", f.gpu_ms));
  s.stages.push_back(makeDistribution("frame time", "ms", frame_ms));
  s.stages.push_back(makeDistribution("motion-to-photon", "ms", mtp_ms));
  s.stages.push_back(makeDistribution("glass-to-glass", "ms", g2g_ms));
  s.median_frame_time_ms = s.stages[3].p50;
  if (s.median_frame_time_ms > 0.0)
    for (double ms : frame_ms)
      if (ms > 1.5 * s.median_frame_time_ms)
        s.skipped_refreshes +=
            static_cast<std::size_t>(std::lround(ms / s.median_frame_time_ms)) - 1;
  return s;
}

CaptureStats captureStats(const CaptureLog& c) {
  CaptureStats s;
  s.frame_count = c.seq_index.size();
  std::vector<double> publish_ms;
  for (std::size_t i = 0; i < c.capture_ns.size(); ++i) {
    publish_ms.push_back(core::nsToMs(c.publish_ns[i] - c.capture_ns[i]));
    if (i > 0 && c.seq_index[i] > c.seq_index[i - 1] + 1)
      s.sequence_gaps += c.seq_index[i] - c.seq_index[i - 1] - 1;
  }
  s.stages.push_back(makeDistribution("capture to mailbox", "ms", publish_ms));
  if (!c.dropped_count.empty())
    s.dropped_in_mailbox = c.dropped_count.back() - c.dropped_count.front();
  return s;
}

}  // namespace periscope::analysis
