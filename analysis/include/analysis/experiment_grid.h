// analysis/experiment_grid.h — `periscope experiment`'s grid of settings and its table
// (thesis ch. 6: one row of Ψ, τ and latency per setting). Pure: no runs, no files.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "analysis/run_analysis.h"
#include "core/result.h"
#include "robotlink/robotlink_config.h"

namespace periscope::analysis {

struct ExperimentSetting {
  // The virtual controller's protocol: rapid (MoveL) or egm.
  robotlink::SimProtocol robot = robotlink::SimProtocol::kRapid;
  std::string zone = "fine";  // MoveL zonedata (rapid only; "-" for egm)
  int prediction_ms = 40;     // 0: prediction off
  bool reprojection = true;

  std::string name() const;  // e.g. "rapid_fine_p40_reproj-on": the run's folder name
  // Config overrides (key=value) selecting this setting, on top of the experiment's common ones.
  std::vector<std::string> overrides() const;
};

// Which values of each axis to run; the grid is their product, except that EGM has no zone
// (one EGM row per prediction × reprojection).
struct GridChoice {
  std::vector<std::string> robots{"rapid", "egm"};  // robot.sim.protocol spellings
  std::vector<std::string> zones{"fine", "z10"};
  std::vector<int> predictions_ms{0, 20, 40, 95};
  std::vector<bool> reprojections{true, false};
};

// Errors name the bad value: unknown robot or zone, prediction outside 0..100 ms, an empty axis.
core::Result<std::vector<ExperimentSetting>> experimentGrid(const GridChoice& choice);

// One row of the table; a delay is nullopt when the analysis found no reliable one.
struct ExperimentRow {
  ExperimentSetting setting;
  double seconds = 0;
  std::size_t frames = 0;
  double psi_total = 0;                        // head vs robot, Σ six axes (mm·s + deg·s)
  double psi_view = 0;                         // head vs displayed view, Σ roll, pitch, yaw
  std::optional<double> tau_head_robot_ms;     // median of the reliable axes
  std::optional<double> tau_head_view_ms;      // head vs displayed view, roll/pitch/yaw
  std::optional<double> tau_head_view_yaw_ms;  // yaw only (the τ goal, docs/benchmarks.md)
  double mtp_p50_ms = 0, mtp_p99_ms = 0;       // motion-to-photon (head sample -> swap)
  double g2g_p50_ms = 0;                       // glass-to-glass (capture -> swap)
  std::string note;                            // what was missing, if anything
};

// Reads the row's figures: Ψ and τ from the run's analysis, the latency distributions from
// the run's own summary (`stages`, `periscope run`'s summary: it leaves out frames shown before the
// first head sample or camera frame, and counts the display latency).
ExperimentRow experimentRow(const ExperimentSetting& s, const AnalysisResults& r,
                            const std::vector<Distribution>& stages);

std::string markdownTable(const std::vector<ExperimentRow>& rows);
std::string csvTable(const std::vector<ExperimentRow>& rows);  // header + one line per row

}  // namespace periscope::analysis
