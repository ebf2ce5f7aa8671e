// app/experiment/experiment_runner.cpp — one headless run per setting, analysed, then tabled.
#include "app/experiment/experiment_runner.h"

#include <fmt/format.h>

#include <array>
#include <fstream>

#include "app/app_config.h"
#include "app/run/run_session.h"
#include "robotlink/head_mapping.h"

namespace periscope::app::experiment {
namespace {

namespace fs = std::filesystem;

core::Status writeFile(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::trunc);
  out << text;
  out.close();
  if (!out) return core::Error{file.string() + ": cannot write"};
  return {};
}

}  // namespace

core::Result<ExperimentOutput> runExperiment(const std::vector<ExperimentSetting>& grid,
                                             const ExperimentOptions& options) {
  if (grid.empty()) return core::Error{"experiment: the grid is empty"};
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) return core::Error{options.out_dir.string() + ": cannot create: " + ec.message()};

  analysis::AnalyzeOptions analyze;
  analyze.R_base_hmd = Eigen::Quaterniond(robotlink::R_base_hmd());

  ExperimentOutput out;
  for (const auto& setting : grid) {
    const fs::path dir = options.out_dir / setting.name();
    fs::remove_all(dir, ec);
    fs::create_directories(dir, ec);
    if (ec) return core::Error{dir.string() + ": cannot create: " + ec.message()};

    // A small off-screen display unless the user says otherwise; then the user's overrides;
    // then the setting; then what makes it an unattended run into its own folder.
    std::vector<std::string> o = {"display.window_width_px=960", "display.window_height_px=540"};
    o.insert(o.end(), options.overrides.begin(), options.overrides.end());
    const auto own = setting.overrides();
    o.insert(o.end(), own.begin(), own.end());
    for (std::string forced :
         {std::string("display.mode=headless"), std::string("audio.enabled=false"),
          std::string("run.engage_at_start=true"),
          fmt::format("run.seconds={}", options.seconds_per_run),
          "telemetry.directory=\"" + dir.string() + "\""})
      o.push_back(std::move(forced));

    auto loaded = loadAppConfig(options.config_file, o);
    if (!loaded) return core::Error{setting.name() + ": " + loaded.error().message};
    auto summary = run::runPeriscope(loaded->config);
    if (!summary) return core::Error{setting.name() + ": " + summary.error().message};

    const std::array<fs::path, 1> inputs{dir};
    auto results = analysis::analyzeInputs(inputs, analyze);
    if (!results) return core::Error{setting.name() + ": " + results.error().message};
    ExperimentRow row = experimentRow(setting, *results, summary->stages);
    if (row.seconds == 0) row.seconds = summary->seconds;
    if (options.on_row) options.on_row(row);
    out.rows.push_back(std::move(row));
  }

  out.markdown = options.out_dir / "experiment.md";
  out.csv = options.out_dir / "experiment.csv";
  if (auto s = writeFile(out.markdown, "# periscope experiment\n\n" + markdownTable(out.rows));
      !s.ok())
    return s.error();
  if (auto s = writeFile(out.csv, csvTable(out.rows)); !s.ok()) return s.error();
  return out;
}

}  // namespace periscope::app::experiment
