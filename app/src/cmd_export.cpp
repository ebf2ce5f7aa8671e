// app/src/cmd_export.cpp — `periscope export RUN --csv`: a run's run.mcap as the CSV files the
// deprecated telemetry.format = "csv" writes (same names, columns and number formats), for
// scripts written against them.
#include <iostream>

#include "app/src/commands.h"
#include "core/telemetry.h"
#include "core/telemetry_log.h"

namespace periscope::app {
namespace {

// RUN is a run folder or its run.mcap.
std::filesystem::path mcapOf(const std::filesystem::path& run) {
  return std::filesystem::is_directory(run) ? run / core::kTelemetryMcapFile : run;
}

}  // namespace

void addExportCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand("export", "Export a run's run.mcap to other formats");
  auto run = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto csv = std::make_shared<bool>(false);
  cmd->add_option("run", *run, "Run folder (or its run.mcap)")->required();
  cmd->add_flag("--csv", *csv, "One CSV file per stream, as telemetry.format = \"csv\" writes")
      ->required();
  cmd->add_option("--out", *out, "Folder for the files (default: the run folder)");
  cmd->callback([&ctx, run, out, csv] {
    (void)*csv;  // CSV is the only export so far; the flag names it
    const auto file = mcapOf(*run);
    auto log = core::readTelemetryMcap(file);
    if (!log) {
      std::cerr << "periscope export: " << log.error().message << "\n";
      ctx.exit_code = kExitRuntimeFailure;
      return;
    }
    for (const auto& p : log->problems)
      std::cerr << "periscope export: " << file.string() << ": " << p << "\n";
    const std::filesystem::path dir =
        out->empty() ? file.parent_path() : std::filesystem::path(*out);
    if (auto st = core::exportTelemetryCsv(*log, dir); !st) {
      std::cerr << "periscope export: " << st.error().message << "\n";
      ctx.exit_code = kExitRuntimeFailure;
      return;
    }
    std::size_t rows = 0;
    for (const auto& t : log->tables) rows += t.rows.size();
    std::cout << "exported " << log->tables.size() << " streams (" << rows << " rows) to "
              << dir.string() << (log->complete ? "" : " (the file had no summary: cut off?)")
              << "\n";
  });
}

void addTelemetryCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand("telemetry", "Look after recorded runs");
  cmd->require_subcommand(1);
  auto* repair = cmd->add_subcommand(
      "repair", "Give a killed run's run.mcap its summary and indexes (keeps every whole chunk)");
  auto run = std::make_shared<std::string>();
  repair->add_option("run", *run, "Run folder (or its run.mcap)")->required();
  repair->callback([&ctx, run] {
    const auto file = mcapOf(*run);
    auto r = core::repairTelemetryMcap(file);
    if (!r) {
      std::cerr << "periscope telemetry repair: " << r.error().message << "\n";
      ctx.exit_code = kExitRuntimeFailure;
      return;
    }
    if (r->was_complete) {
      std::cout << file.string() << " is complete; nothing to repair\n";
      return;
    }
    for (const auto& p : r->problems) std::cout << "  found: " << p << "\n";
    std::cout << "repaired " << file.string() << ": " << r->messages << " messages in " << r->chunks
              << " chunks kept, " << r->dropped_bytes << " bytes of a cut-off record dropped\n";
  });
}

}  // namespace periscope::app
