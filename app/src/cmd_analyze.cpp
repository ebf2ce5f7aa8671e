// app/src/cmd_analyze.cpp — `periscope analyze`: Ψ, τ and latency statistics of a run, as a report.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include "analysis/report.h"
#include "analysis/run_analysis.h"
#include "app/src/cli_choice.h"
#include "app/src/commands.h"
#include "teleop/head_mapping.h"

namespace periscope::app {
namespace {

struct AnalyzeArgs {
  std::vector<std::string> inputs;
  std::string out_dir;  // empty: <first input's directory>/report
  analysis::PlotFormat plot_format = analysis::PlotFormat::kSvg;
  double max_lag_ms = 1000.0;
  double min_correlation = 0.5;
  double min_psr = 2.0;
  double delay_rate_hz = 250.0;
  std::vector<double> hmd_to_base;  // qw qx qy qz; empty: teleop::R_base_hmd()
  double thesis_time_unit_s = 1.0;
  std::string thesis_head_euler = "rpy";
  std::string thesis_robot_euler = "rpy";
  bool thesis_degrees = false;
};

std::filesystem::path defaultOutDir(const std::string& first_input) {
  const std::filesystem::path p(first_input);
  if (std::filesystem::is_directory(p)) return p / "report";
  return (p.has_parent_path() ? p.parent_path() : std::filesystem::path(".")) / "report";
}

void printSummary(const analysis::AnalysisResults& r, const analysis::WrittenReport& w) {
  using analysis::fixed;
  for (const auto& t : r.tracking) {
    std::cout << t.title << ": Psi " << fixed(t.metrics.psi_total, 2) << ", tau ";
    if (t.reliable_axes)
      std::cout << fixed(t.tau_median_reliable_s * 1e3, 1) << " ms (median of " << t.reliable_axes
                << " reliable axes)\n";
    else
      std::cout << "no reliable delay\n";
  }
  if (r.audio_latency)
    std::cout << "audio latency (measured): p50 " << fixed(r.audio_latency->p50, 2) << " ms\n";
  else if (r.audio_buffering)
    std::cout << "audio: no measured latency; configured buffering p50 "
              << fixed(r.audio_buffering->p50, 2) << " ms\n";
  if (r.frames)
    for (const auto& d : r.frames->stages)
      if (d.name == "motion-to-photon" || d.name == "glass-to-glass")
        std::cout << d.name << ": p50 " << fixed(d.p50, 2) << " ms, p99 " << fixed(d.p99, 2)
                  << " ms, max " << fixed(d.max, 2) << " ms\n";
  std::cout << "report: " << w.markdown.string() << " and " << w.html.string() << " ("
            << w.plots.size() << " plots)\n";
}

}  // namespace

void addAnalyzeCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "analyze", "Tracking (Psi, tau) and latency analysis of run logs, with plots and a report");
  auto args = std::make_shared<AnalyzeArgs>();
  cmd->add_option("inputs", args->inputs,
                  "Run directories or files: telemetry CSVs, or two thesis logs (head, robot)")
      ->required();
  cmd->add_option("-o,--out", args->out_dir, "Report folder (default: <run dir>/report)");
  cmd->add_option("--plot-format", args->plot_format, "Figure format: svg (default) or png")
      ->transform(CLI::CheckedTransformer(enumMap(analysis::kPlotFormatNames)));
  cmd->add_option("--max-lag-ms", args->max_lag_ms, "Delay search window ± (ms)")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--min-correlation", args->min_correlation,
                  "Peak correlation needed for a reliable delay")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--min-psr", args->min_psr, "Peak-to-sidelobe ratio needed for a reliable delay")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--delay-rate-hz", args->delay_rate_hz, "Uniform grid the delay is computed on")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--hmd-to-base", args->hmd_to_base,
                  "Rotation of the HMD frame in the robot base frame as qw qx qy qz "
                  "(default: the head-to-robot mapping, x_base = -z_hmd, y_base = -x_hmd, "
                  "z_base = y_hmd). Thesis logs: the head log is in the HMD frame and the robot "
                  "log in the base frame; 1 0 0 0 compares two logs in one frame")
      ->expected(4);
  cmd->add_option("--thesis-time-unit-s", args->thesis_time_unit_s,
                  "Seconds per time unit in thesis logs")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--thesis-head-euler", args->thesis_head_euler,
                  "Euler field order in the thesis head log (letters r p y)")
      ->capture_default_str();
  cmd->add_option("--thesis-robot-euler", args->thesis_robot_euler,
                  "Euler field order in the thesis robot log (the RAPID logger wrote pyr)")
      ->capture_default_str();
  cmd->add_flag("--thesis-degrees", args->thesis_degrees,
                "Thesis log Euler angles are degrees (default radians)");

  cmd->callback([&ctx, args] {
    analysis::AnalyzeOptions options;
    options.tracking.delay.max_lag_s = args->max_lag_ms / 1e3;
    options.tracking.delay.min_correlation = args->min_correlation;
    options.tracking.delay.min_peak_to_sidelobe = args->min_psr;
    options.tracking.delay_sample_hz = args->delay_rate_hz;
    // The same HMD-to-base axes the robot link maps the head with (docs/frames.md).
    options.R_base_hmd = Eigen::Quaterniond(teleop::R_base_hmd());
    if (!args->hmd_to_base.empty()) {
      const auto& q = args->hmd_to_base;
      auto n = core::normalizedQuaternion(Eigen::Quaterniond(q[0], q[1], q[2], q[3]));
      if (!n) {
        spdlog::error("--hmd-to-base: {}", n.error().message);
        ctx.exit_code = 2;
        return;
      }
      options.R_base_hmd = *n;
    }
    for (auto* o : {&options.thesis_reference, &options.thesis_follower}) {
      o->time_unit_s = args->thesis_time_unit_s;
      o->euler_in_degrees = args->thesis_degrees;
    }
    options.thesis_reference.euler_order = args->thesis_head_euler;
    options.thesis_follower.euler_order = args->thesis_robot_euler;

    std::vector<std::filesystem::path> inputs(args->inputs.begin(), args->inputs.end());
    auto results = analysis::analyzeInputs(inputs, options);
    if (!results) {
      spdlog::error("{}", results.error().message);
      ctx.exit_code = 1;
      return;
    }
    for (const auto& w : results->warnings) spdlog::warn("{}", w);
    for (const auto& n : results->notes) spdlog::warn("{}", n);
    const std::filesystem::path out = args->out_dir.empty() ? defaultOutDir(args->inputs.front())
                                                            : std::filesystem::path(args->out_dir);
    auto written = analysis::writeReport(*results, out, args->plot_format);
    if (!written) {
      spdlog::error("{}", written.error().message);
      ctx.exit_code = 1;
      return;
    }
    printSummary(*results, *written);
  });
}

}  // namespace periscope::app
