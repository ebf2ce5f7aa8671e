// app/src/experiment/experiment_runner.cpp — one headless run per setting, analysed, then tabled.
#include "app/src/experiment/experiment_runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "teleop/head_mapping.h"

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

// A TOML basic string: the override parser reads the value as TOML.
std::string tomlString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

core::Result<ExperimentOutput> runExperiment(const std::vector<ExperimentSetting>& grid,
                                             const ExperimentOptions& options) {
  if (grid.empty()) return core::Error{"experiment: the grid is empty"};
  std::error_code ec;
  const fs::path out_dir = fs::absolute(options.out_dir, ec).lexically_normal();
  if (ec) return core::Error{options.out_dir.string() + ": cannot resolve: " + ec.message()};
  fs::create_directories(out_dir, ec);
  if (ec) return core::Error{out_dir.string() + ": cannot create: " + ec.message()};

  analysis::AnalyzeOptions analyze;
  analyze.R_base_hmd = Eigen::Quaterniond(teleop::R_base_hmd());

  ExperimentOutput out;
  for (std::size_t index = 0; index < grid.size(); ++index) {
    const ExperimentSetting& setting = grid[index];
    const fs::path dir = out_dir / setting.name();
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
          "telemetry.directory=" + tomlString(dir.string())})
      o.push_back(std::move(forced));

    auto loaded = loadAppConfig(options.config_file, o);
    if (!loaded) return core::Error{setting.name() + ": " + loaded.error().message};
    run::RunHooks hooks;
    if (options.on_progress) {
      // Reported from the frames' own swap times, so a slow start-up is not counted as run time.
      hooks.on_frame = [&, first_ns = core::TimestampNs{0}, next_s = 0.0](
                           const teleop::FrameRecord& f, run::RunControl&) mutable {
        if (f.swap_ns <= 0) return;
        if (first_ns == 0) first_ns = f.swap_ns;
        const double elapsed_s = core::nsToS(f.swap_ns - first_ns);
        if (elapsed_s < next_s) return;
        next_s = std::floor(elapsed_s) + 1.0;
        options.on_progress(setting, index, std::min(elapsed_s, options.seconds_per_run),
                            options.seconds_per_run);
      };
    }
    auto summary = run::runPeriscope(loaded->config, hooks);
    if (!summary) return core::Error{setting.name() + ": " + summary.error().message};

    const std::array<fs::path, 1> inputs{dir};
    auto results = analysis::analyzeInputs(inputs, analyze);
    if (!results) return core::Error{setting.name() + ": " + results.error().message};
    ExperimentRow row = experimentRow(setting, *results, summary->stages);
    if (row.seconds == 0) row.seconds = summary->seconds;
    if (options.on_row) options.on_row(row);
    out.rows.push_back(std::move(row));
  }

  out.markdown = out_dir / "experiment.md";
  out.csv = out_dir / "experiment.csv";
  if (auto s = writeFile(out.markdown, "# periscope experiment\n\n" + markdownTable(out.rows));
      !s.ok())
    return s.error();
  if (auto s = writeFile(out.csv, csvTable(out.rows)); !s.ok()) return s.error();
  return out;
}

}  // namespace periscope::app::experiment
