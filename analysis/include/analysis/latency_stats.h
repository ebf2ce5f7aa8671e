// analysis/latency_stats.h — frame-timing and latency distributions from `periscope run` logs.
//
// Motion-to-photon = swap_ns − pose_sample_ns (photon time taken as the buffer swap);
// glass-to-glass = swap_ns − capture_ns; frame time = successive swap_ns differences.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/log_readers.h"

namespace periscope::analysis {

struct Distribution {
  std::string name;             // "motion-to-photon"
  std::string unit;             // "ms"
  std::vector<double> samples;  // sorted ascending
  double p50 = 0, p95 = 0, p99 = 0, max = 0, mean = 0;
};

// Sorts `samples` and fills the percentiles (linear between closest ranks); non-finite values
// are dropped first.
Distribution makeDistribution(std::string name, std::string unit, std::vector<double> samples);

// The q-quantile (0..1) of sorted samples; 0 for none.
double quantileSorted(std::span<const double> sorted, double q);

struct FrameStats {
  std::vector<Distribution> stages;  // upload, draw, gpu, frame time, MTP, G2G
  std::size_t frame_count = 0;
  std::size_t late_frames = 0;        // missed_vsync_flag set
  std::size_t skipped_refreshes = 0;  // display intervals beyond 1.5× the median, in refreshes
  double median_frame_time_ms = 0.0;
};
FrameStats frameStats(const FramesLog& frames);

struct CaptureStats {
  std::vector<Distribution> stages;  // capture → publish
  std::size_t frame_count = 0;
  std::int64_t dropped_in_mailbox = 0;  // last dropped_count − first (a running count)
  std::int64_t sequence_gaps = 0;       // seq_index numbers never seen
};
CaptureStats captureStats(const CaptureLog& capture);

}  // namespace periscope::analysis
