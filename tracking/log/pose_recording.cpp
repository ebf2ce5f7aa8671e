// tracking/log/pose_recording.cpp — a pose source polled into the pose CSV.
#include "tracking/pose_recording.h"

#include <optional>
#include <ostream>

#include "core/clock.h"
#include "core/stop_signal.h"
#include "tracking/pose_log.h"

namespace periscope::tracking {

std::int64_t recordPoseLog(PoseSource& source, std::ostream& out, double duration_s,
                           double poll_hz) {
  out << poseLogHeader();
  const core::DurationNs period_ns = core::sToNs(1.0 / poll_hz);
  const core::TimestampNs start = core::Clock::nowNs();
  const core::TimestampNs end = start + core::sToNs(duration_s);
  std::int64_t written = 0;
  std::optional<core::TimestampNs> last_time;
  for (core::TimestampNs tick = start; tick < end && !core::stopRequested(); tick += period_ns) {
    core::Clock::sleepUntilNs(tick);
    const auto pose = source.latest();
    if (!pose || (last_time && pose->time_ns <= *last_time)) continue;
    last_time = pose->time_ns;
    out << poseLogRow(*pose);
    ++written;
  }
  out.flush();
  return written;
}

}  // namespace periscope::tracking
