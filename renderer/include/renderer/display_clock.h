// renderer/display_clock.h — when the frame being drawn now will reach the operator's eyes.
//
// A loop that keeps up presents once per refresh; one that does not (software GL, a loaded
// machine) presents once per measured frame interval, and predicting for the nominal refresh
// would show the head where it was, not where it is. So the prediction is one frame interval
// (smoothed over ~8 frames, at least one refresh) after the last present, moved onto the refresh
// grid no earlier than now, plus the display's scan-out latency. Pure; no GL; one thread.
#pragma once

#include "core/clock.h"

namespace periscope::renderer {

class DisplayClock {
 public:
  DisplayClock(double refresh_hz, core::DurationNs display_latency_ns);

  // The predicted display time of a frame drawn at `now_ns`.
  core::TimestampNs predictDisplayNs(core::TimestampNs now_ns) const;
  // After each present: the time it returned (FrameTiming::swap_ns).
  void onPresent(core::TimestampNs swap_ns);

  core::DurationNs periodNs() const { return period_ns_; }
  core::DurationNs displayLatencyNs() const { return display_latency_ns_; }
  double frameIntervalNs() const { return frame_interval_ns_; }

 private:
  core::DurationNs period_ns_;
  core::DurationNs display_latency_ns_;
  double frame_interval_ns_;
  core::TimestampNs last_present_ns_ = 0;
};

}  // namespace periscope::renderer
