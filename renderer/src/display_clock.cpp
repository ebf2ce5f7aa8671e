// renderer/src/display_clock.cpp — display-time prediction from present times.
#include "renderer/display_clock.h"

#include <algorithm>

namespace periscope::renderer {

DisplayClock::DisplayClock(double refresh_hz, core::DurationNs display_latency_ns)
    : period_ns_(static_cast<core::DurationNs>(1e9 / refresh_hz)),
      display_latency_ns_(display_latency_ns),
      frame_interval_ns_(static_cast<double>(period_ns_)) {}

core::TimestampNs DisplayClock::predictDisplayNs(core::TimestampNs now_ns) const {
  const core::DurationNs interval_ns =
      std::max<core::DurationNs>(period_ns_, static_cast<core::DurationNs>(frame_interval_ns_));
  core::TimestampNs display_ns = (last_present_ns_ != 0 ? last_present_ns_ : now_ns) + interval_ns;
  while (display_ns < now_ns) display_ns += period_ns_;
  return display_ns + display_latency_ns_;
}

void DisplayClock::onPresent(core::TimestampNs swap_ns) {
  // Smoothed over ~8 frames: follows a change of pace within a few frames, ignores one hitch.
  if (last_present_ns_ != 0)
    frame_interval_ns_ += 0.125 * (double(swap_ns - last_present_ns_) - frame_interval_ns_);
  last_present_ns_ = swap_ns;
}

}  // namespace periscope::renderer
