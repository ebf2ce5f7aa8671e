// tracking/pose_recording.h — `periscope record-pose`'s loop: a pose source polled at a fixed
// rate into the Periscope pose CSV (pose_log.h), which `pose.source = "log"` replays.
// Threads: the caller's; it sleeps between polls.
#pragma once

#include <cstdint>
#include <iosfwd>

#include "tracking/pose_source.h"

namespace periscope::tracking {

// Writes the header, then polls `source` every 1 / `poll_hz` s for `duration_s` (or until
// core::stopRequested()), writing each fresh sample: only a time_ns newer than the last one
// written (a repeated time means the source had nothing newer). Returns the rows written; the
// caller checks `out` for a failed write.
std::int64_t recordPoseLog(PoseSource& source, std::ostream& out, double duration_s,
                           double poll_hz);

}  // namespace periscope::tracking
