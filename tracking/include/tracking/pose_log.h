// tracking/pose_log.h — recorded head-pose logs: parse, write, and sample between keys.
//
// Two formats are read:
//  - Periscope CSV (what `periscope record-pose` writes; the same columns as head_pose.csv):
//    a header row naming `time_ns, x_mm, y_mm, z_mm, qw, qx, qy, qz` in any order (extra
//    columns ignored), then one row per sample.
//  - The thesis's log: no header, one sample per line, `t x y z q1 q2 q3 q4` separated by
//    spaces and/or `_`, time in seconds, millimetres, q1 = w (RAPID's quaternion order).
//  - A run's run.mcap (or its folder): its /head/pose topic, the same samples head_pose.csv
//    holds (`periscope predict --log runs/latest`, `pose.log_file = "runs/.../run.mcap"`).
// Samples must be in strictly increasing time; quaternions are normalised (a zero one is an
// error naming the line).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/pose.h"
#include "core/result.h"

namespace periscope::tracking {

struct PoseLog {
  std::vector<core::Pose> samples;  // time_ns on the log's own time base, increasing
  core::TimestampNs startNs() const { return samples.front().time_ns; }
  core::TimestampNs endNs() const { return samples.back().time_ns; }
};

// `what` names the text in errors (a file name). At least one sample is required. With
// `max_norm_error` >= 0 a quaternion whose norm is further than that from 1 is an error naming
// the line (for evaluation, where a silently renormalised sample would hide a broken log).
core::Result<PoseLog> parsePoseLog(std::string_view text, std::string_view what,
                                   double max_norm_error = -1.0);
core::Result<PoseLog> readPoseLog(const std::filesystem::path& file, double max_norm_error = -1.0);

// The pose at `time_ns`: linear in position, slerp in orientation between the two keys around
// it (not the nearest key); the first/last sample outside the log's span. O(log n).
core::Pose samplePoseLog(const PoseLog& log, core::TimestampNs time_ns);

// The Periscope CSV format, one line each (with '\n').
std::string poseLogHeader();
std::string poseLogRow(const core::Pose& pose);

}  // namespace periscope::tracking
