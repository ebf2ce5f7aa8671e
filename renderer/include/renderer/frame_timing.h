// renderer/frame_timing.h — per-frame render timing: CPU stages, GPU pass, missed vsync.
//
// FrameTiming is a plain value the run loop copies into its `frames.csv` record (upload_ms,
// draw_ms, gpu_ms, swap_ns, missed_vsync_flag; docs/telemetry.md). GPU times come from a ring
// of timer queries read only once the driver says they are available, so reading never stalls;
// a frame's GPU time therefore arrives a few frames later, tagged with its frame index.
#pragma once

#include <array>
#include <cstdint>

#include "core/clock.h"

namespace periscope::renderer {

struct FrameTiming {
  std::int64_t display_index = 0;
  double upload_ms = 0;           // CPU: copy into the PBO and the texture update call
  double draw_ms = 0;             // CPU: issuing the distortion pass
  core::TimestampNs swap_ns = 0;  // when the buffer swap returned (0 offscreen)
  bool missed_vsync = false;
  // Newest GPU pass time available at this frame, and the frame it belongs to (-1: none yet).
  double gpu_ms = -1;
  std::int64_t gpu_display_index = -1;
};

// Missed-vsync detection from swap-return times: an interval longer than 1.5 refresh periods
// means at least one refresh showed the previous frame again. Pure; no GL.
class VsyncMonitor {
 public:
  explicit VsyncMonitor(double refresh_hz)
      : period_ns_(static_cast<core::DurationNs>(1e9 / refresh_hz)) {}
  // Returns true if the interval since the previous swap missed a refresh.
  bool onSwap(core::TimestampNs swap_ns) {
    const bool missed = last_ns_ != 0 && (swap_ns - last_ns_) * 2 > period_ns_ * 3;
    last_ns_ = swap_ns;
    if (missed) ++missed_count_;
    return missed;
  }
  std::int64_t missedCount() const { return missed_count_; }
  core::DurationNs periodNs() const { return period_ns_; }

 private:
  core::DurationNs period_ns_;
  core::TimestampNs last_ns_ = 0;
  std::int64_t missed_count_ = 0;
};

// GL_TIME_ELAPSED queries in a ring (needs a current context; create and use on one thread).
class GpuTimerRing {
 public:
  static constexpr int kSize = 8;  // frames in flight before a slot is reused
  GpuTimerRing();
  ~GpuTimerRing();
  GpuTimerRing(const GpuTimerRing&) = delete;
  GpuTimerRing& operator=(const GpuTimerRing&) = delete;

  void begin(std::int64_t display_index);  // skips timing (slot busy) rather than stall
  void end();
  // Collects every finished query without waiting; updates the newest result.
  void poll();
  double newestMs() const { return newest_ms_; }
  std::int64_t newestIndex() const { return newest_index_; }

 private:
  std::array<unsigned, kSize> queries_{};
  std::array<std::int64_t, kSize> pending_index_{};  // -1: slot free
  int active_slot_ = -1;
  core::TimestampNs created_ns_ = 0;
  std::int64_t next_ = 0;
  double newest_ms_ = -1;
  std::int64_t newest_index_ = -1;
};

}  // namespace periscope::renderer
