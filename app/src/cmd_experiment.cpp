// app/src/cmd_experiment.cpp — `periscope experiment`: the thesis's chapter 6 experiment on the
// simulated cell, one headless run per setting, one table of Ψ, τ and latency.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <iostream>

#include "app/src/commands.h"
#include "app/src/experiment/experiment_runner.h"

namespace periscope::app {

void addExperimentCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "experiment",
      "Run the simulated cell headlessly over a grid of settings (MoveL/EGM, zone, prediction, "
      "reprojection) and tabulate Psi, tau and motion-to-photon");
  struct Args {
    analysis::GridChoice grid;
    std::vector<std::string> reprojection{"on", "off"};
    double seconds = 20.0;  // the thesis compared settings over [0, 20] s
    std::string out = "experiment";
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--robot", a->grid.robots, "Robot modes: rapid (MoveL) and/or egm")
      ->delimiter(',')
      ->check(CLI::IsMember(core::enumSpellings(robotlink::kSimProtocolNames)))
      ->capture_default_str();
  cmd->add_option("--zone", a->grid.zones, "MoveL zonedata (rapid only): fine, z1, z5, z10, ...")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--prediction", a->grid.predictions_ms,
                  "Prediction horizons, ms (0: prediction off)")
      ->delimiter(',')
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  cmd->add_option("--reprojection", a->reprojection, "Reprojection: on and/or off")
      ->delimiter(',')
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--seconds", a->seconds, "Length of each run, seconds")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Folder for the runs (one subfolder each) and the table")
      ->capture_default_str();

  cmd->callback([&ctx, a] {
    a->grid.reprojections.clear();
    for (const auto& r : a->reprojection) a->grid.reprojections.push_back(r == "on");
    auto grid = analysis::experimentGrid(a->grid);
    if (!grid) {
      spdlog::error("{}", grid.error().message);
      ctx.exit_code = 2;
      return;
    }
    // Validate the user's configuration once before spending minutes on runs.
    if (!ctx.loadConfig()) return;
    experiment::ExperimentOptions o;
    o.config_file = ctx.config_file;
    o.overrides = ctx.overrides;
    o.seconds_per_run = a->seconds;
    o.out_dir = a->out;
    std::size_t done = 0;
    const std::size_t total = grid->size();
    // Progress inside each run: rewritten in place on a terminal, a line every 5 s otherwise
    // (a log file or a pipe).
    const bool tty = ::isatty(STDOUT_FILENO) != 0;
    bool progress_shown = false;
    long last_printed_s = -1;
    std::size_t last_index = total;
    o.on_progress = [&](const analysis::ExperimentSetting& s, std::size_t index, double elapsed_s,
                        double total_s) {
      const auto whole = static_cast<long>(elapsed_s);
      if (index != last_index) last_printed_s = -1;
      last_index = index;
      if (!tty && last_printed_s >= 0 && whole < last_printed_s + 5) return;
      last_printed_s = whole;
      std::cout << fmt::format("{}[{}/{}] {}: {}/{:.0f} s{}", tty ? "\r" : "", index + 1, total,
                               s.name(), whole, total_s, tty ? "" : "\n")
                << std::flush;
      progress_shown = tty;
    };
    o.on_row = [&](const analysis::ExperimentRow& r) {
      if (progress_shown) std::cout << "\r\033[K";  // clear the progress line
      progress_shown = false;
      auto tau = [](const std::optional<double>& v) {
        return v ? fmt::format("{:.1f} ms", *v) : std::string("none");
      };
      std::cout << fmt::format(
                       "[{}/{}] {}: Psi {:.1f}, tau head->robot {}, head->view {}, "
                       "MTP p50 {:.1f} ms\n",
                       ++done, total, r.setting.name(), r.psi_total, tau(r.tau_head_robot_ms),
                       tau(r.tau_head_view_ms), r.mtp_p50_ms)
                << std::flush;
    };
    std::cout << fmt::format("periscope experiment: {} runs of {:.0f} s into {}\n", total,
                             a->seconds, a->out)
              << std::flush;
    auto out = experiment::runExperiment(*grid, o);
    if (!out) {
      spdlog::error("{}", out.error().message);
      ctx.exit_code = 1;
      return;
    }
    std::cout << "\n"
              << analysis::markdownTable(out->rows) << "\ntable: " << out->markdown.string()
              << " and " << out->csv.string() << "\n";
  });
}

}  // namespace periscope::app
