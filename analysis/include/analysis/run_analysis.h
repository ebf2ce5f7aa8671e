// analysis/run_analysis.h — what `periscope analyze` reads and computes from a run's files.
//
// Inputs are run directories or files. In a directory only the telemetry streams are read, by
// name (head_pose.csv, robot_state.csv, robot_target.csv, frames.csv, capture.csv, commands.csv,
// audio.csv; docs/telemetry.md); anything else there is listed in `notes` and ignored. A file
// given by name that is not a stream is a thesis-style log, and two of them form one pair: the
// first is the reference (the head), the second the follower (the robot).
// Pairs compared (docs/analysis.md):
//   head_pose → robot_state   head vs actual camera pose; the robot pose is rotated into the HMD
//                             frame by R_base_hmd⁻¹ and constant offsets are fitted
//   robot_target → robot_state  commanded vs actual, no offsets, both seen in the HMD's axes
//   head_pose → frames view_q   what the operator saw (at swap time) vs the head: roll, pitch and
//                             yaw only, rotated like robot_state, orientation offset fitted
//   thesis log 1 → thesis log 2  the head log in the HMD frame, the robot log in the base frame
//                             (as the thesis recorded them): rotated like robot_state, offsets
//                             fitted. R_base_hmd = identity compares two logs in one frame.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/latency_stats.h"
#include "analysis/log_readers.h"
#include "analysis/tracking_analysis.h"
#include "core/result.h"

namespace periscope::analysis {

struct AnalyzeOptions {
  // The HMD frame seen from the robot base. The caller owns the mapping: `periscope analyze`
  // passes tracking::R_base_hmd() (docs/frames.md). Identity: both logs in one frame.
  Eigen::Quaterniond R_base_hmd = Eigen::Quaterniond::Identity();
  TrackingOptions tracking;  // delay options and grid; rotation/offsets are set per pair
  ThesisLogOptions thesis_reference;
  ThesisLogOptions thesis_follower;
};

struct AnalysisResults {
  std::vector<std::string> sources;  // files read
  std::vector<TrackingResult> tracking;
  std::optional<FrameStats> frames;
  std::optional<CaptureStats> capture;
  std::optional<Distribution> command_round_trip;
  std::optional<Distribution> audio_latency;    // measured round trip, when audio.csv has one
  std::optional<Distribution> audio_buffering;  // what the configured buffers add up to
  std::size_t audio_rows = 0;
  std::int64_t audio_underruns = 0, audio_overruns = 0;
  std::vector<std::string> notes;     // what could not be compared or was ignored, and why
  std::vector<std::string> warnings;  // damage tolerated: "file:line: ..., row dropped"
};

// Fails on the first unreadable or broken file (file, line and reason; a cut-off last line is
// only a warning) or if nothing in the inputs can be analysed.
core::Result<AnalysisResults> analyzeInputs(std::span<const std::filesystem::path> inputs,
                                            const AnalyzeOptions& options = {});

}  // namespace periscope::analysis
