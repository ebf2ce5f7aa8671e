// analysis/log_readers.h — typed readers for Periscope telemetry and the thesis's logs.
//
// Column names and units are those of docs/telemetry.md; columns are found by name. Every error
// names the file, line and reason. Pose logs must be in time order; a repeated time stamp keeps
// the later row (a logger that stamps with a coarse clock repeats times). A cut-off last line is
// dropped and reported in the log's `warnings` ("file:line: ...", csv_table.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/pose.h"
#include "core/result.h"

namespace periscope::analysis {

struct PoseLog {
  std::vector<core::Pose> poses;
  std::vector<std::string> warnings;
};

// head_pose.csv, robot_target.csv, robot_state.csv: time_ns, x_mm, y_mm, z_mm, qw, qx, qy, qz.
core::Result<PoseLog> readTelemetryPoses(const std::filesystem::path& file);

// The thesis's logs, header-less, fields separated by spaces, '_' or ';' (see csv_table.h):
//   8 fields: time x y z q1 q2 q3 q4   (quaternion, `quaternion_order` names the fields)
//   7 fields: time x y z a1 a2 a3      (three Euler angles, `euler_order` names the fields)
// Positions are millimetres. The RAPID logger wrote radians and Oculus's GetEulerAngles gives
// radians, hence the default.
struct ThesisLogOptions {
  double time_unit_s = 1.0;               // seconds per time unit (RAPID ClkRead: seconds)
  std::string euler_order = "rpy";        // letters r, p, y in field order (thesis robot: "pyr")
  bool euler_in_degrees = false;          // false: radians
  std::string quaternion_order = "wxyz";  // letters w, x, y, z in field order (ABB q1 = w)
};
core::Result<PoseLog> readThesisLog(const std::filesystem::path& file,
                                    const ThesisLogOptions& options = {});

// frames.csv: one row per displayed frame.
struct FramesLog {
  std::vector<std::int64_t> pose_sample_ns, capture_ns, swap_ns;
  std::vector<double> upload_ms, draw_ms, gpu_ms;
  std::vector<bool> missed_vsync;
  std::vector<Eigen::Quaterniond> view;  // view_q*: orientation shown, robot base frame (unit)
  // Columns that older logs lack: one value per row when the file has them, else empty.
  std::vector<std::int64_t> camera_seq_index;  // -1: no camera frame shown
  std::vector<std::int64_t> robot_pose_ns;     // 0: no camera pose at capture (no reprojection)
  std::vector<double> correction_deg;          // the reprojection's rotation, degrees
  std::vector<bool> hold;                      // hold_flag: the arm was held
  std::vector<std::string> warnings;
};
core::Result<FramesLog> readFramesCsv(const std::filesystem::path& file);

// capture.csv: one row per camera frame taken into the mailbox.
struct CaptureLog {
  std::vector<std::int64_t> seq_index, capture_ns, publish_ns, dropped_count;
  std::vector<std::string> warnings;
};
core::Result<CaptureLog> readCaptureCsv(const std::filesystem::path& file);

// commands.csv: one row per command sent to the controller.
struct CommandsLog {
  std::vector<double> round_trip_ms;
  std::vector<std::string> warnings;
};
core::Result<CommandsLog> readCommandsCsv(const std::filesystem::path& file);

// audio.csv: audio status rows. measured_latency_ms is NaN in rows (or whole logs) without a
// measurement; logs written before the two were told apart have one `latency_ms` column (the
// measurement when there was one, else the configured buffering), read as `legacy_latency_ms`.
struct AudioLog {
  std::vector<double> measured_latency_ms;      // the round trip measured through a loopback
  std::vector<double> configured_buffering_ms;  // what the block sizes and bridge fill add up to
  std::vector<double> legacy_latency_ms;        // older logs only
  std::vector<std::int64_t> underrun_count, overrun_count;
  std::vector<std::string> warnings;
};
core::Result<AudioLog> readAudioCsv(const std::filesystem::path& file);

}  // namespace periscope::analysis
