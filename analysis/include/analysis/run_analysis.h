// analysis/run_analysis.h — what `periscope analyze` reads and computes from a run's files.
//
// Inputs are run directories (their telemetry CSV files, docs/telemetry.md) or files. A file is
// recognised by its name (head_pose.csv, robot_state.csv, robot_target.csv, frames.csv,
// capture.csv, commands.csv, audio.csv); any other file is a thesis-style log, and two of them
// form one pair: the first is the reference (the head), the second the follower (the robot).
// Pairs compared:
//   head_pose → robot_state   head vs actual camera pose; the robot pose is rotated into the HMD
//                             frame by R_base_hmd⁻¹ and constant offsets are fitted
//   robot_target → robot_state  commanded vs actual, same frame, no offsets
//   head_pose → frames view_q   what the operator saw (at swap time) vs the head: roll, pitch and
//                             yaw only, rotated like robot_state, orientation offset fitted
//   thesis log 1 → thesis log 2  as the thesis compared them, with fitted offsets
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
  // passes robotlink::R_base_hmd() (docs/frames.md). Identity: both logs in one frame.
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
  std::optional<Distribution> audio_latency;
  std::int64_t audio_underruns = 0, audio_overruns = 0;
  std::vector<std::string> notes;  // what could not be compared and why
};

// Fails on the first unreadable or broken file (file, line and reason) or if nothing in the
// inputs can be analysed.
core::Result<AnalysisResults> analyzeInputs(std::span<const std::filesystem::path> inputs,
                                            const AnalyzeOptions& options = {});

}  // namespace periscope::analysis
