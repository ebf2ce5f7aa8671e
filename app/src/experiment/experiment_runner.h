// app/src/experiment/experiment_runner.h — runs `periscope run` headlessly once per setting, each
// into its own telemetry folder, analyses each run and writes the table (experiment.md/.csv).
//
// `out_dir` may be relative: it is resolved against the current directory once, at the start.
// Every run uses the same configuration apart from its setting, so the synthetic head trace
// (pose.synthetic_seed) is the same in all of them. Runs are sequential on the calling thread
// (the render loop wants it). τ and Ψ come from analysis::analyzeInputs with the head mapping's
// own R_base_hmd (teleop/head_mapping.h).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>

#include "analysis/experiment_grid.h"

namespace periscope::app::experiment {

// The grid, its rows and tables are analysis's (analysis/experiment_grid.h); running it is app's.
using analysis::csvTable;
using analysis::experimentGrid;
using analysis::ExperimentRow;
using analysis::experimentRow;
using analysis::ExperimentSetting;
using analysis::GridChoice;
using analysis::markdownTable;

struct ExperimentOptions {
  std::optional<std::filesystem::path> config_file;
  std::vector<std::string> overrides;  // the user's key=value, before each setting's own
  double seconds_per_run = 20.0;       // the thesis's Ψ interval; τ needs more than a few seconds
  std::filesystem::path out_dir = "experiment";
  std::function<void(const ExperimentRow&)> on_row;  // after each run (progress); nullable
  // During each run, about once a second of run time, on the render thread: the setting, its
  // 0-based index in the grid, seconds run so far (since its first frame) and seconds to run.
  // Nullable; must return quickly (the frame waits for it).
  std::function<void(const ExperimentSetting&, std::size_t index, double elapsed_s, double total_s)>
      on_progress;
};

struct ExperimentOutput {
  std::vector<ExperimentRow> rows;  // in grid order
  std::filesystem::path markdown, csv;
};

// Errors: an invalid configuration for a setting, a run that fails to start, a run whose
// telemetry cannot be analysed, or a table that cannot be written (each names the setting or
// file).
core::Result<ExperimentOutput> runExperiment(const std::vector<ExperimentSetting>& grid,
                                             const ExperimentOptions& options);

}  // namespace periscope::app::experiment
