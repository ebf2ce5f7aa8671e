// app/src/cmd_export.cpp — `periscope export RUN --csv`: a run's run.mcap as the CSV files the
// deprecated telemetry.format = "csv" writes (same names, columns and number formats), for
// scripts written against them.
#include <cstdio>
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

void repairOne(const std::filesystem::path& file, CommandContext& ctx) {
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
}

void printSizes(const std::filesystem::path& file, const core::TelemetrySizes& s) {
  std::printf(
      "%s: %llu bytes: chunks %llu, message indexes %llu, the rest %llu\n", file.string().c_str(),
      static_cast<unsigned long long>(s.file_bytes), static_cast<unsigned long long>(s.chunk_bytes),
      static_cast<unsigned long long>(s.message_index_bytes),
      static_cast<unsigned long long>(s.file_bytes - s.chunk_bytes - s.message_index_bytes));
  std::printf("%-18s %9s %12s %14s %10s %10s\n", "topic", "messages", "records_B", "zstd_alone_B",
              "index_B", "B/message");
  for (const auto& t : s.topics) {
    const double per = t.messages ? static_cast<double>(t.compressed_bytes + t.index_bytes) /
                                        static_cast<double>(t.messages)
                                  : 0.0;
    std::printf("%-18s %9llu %12llu %14llu %10llu %10.1f\n", t.topic.c_str(),
                static_cast<unsigned long long>(t.messages),
                static_cast<unsigned long long>(t.record_bytes),
                static_cast<unsigned long long>(t.compressed_bytes),
                static_cast<unsigned long long>(t.index_bytes), per);
  }
}

void addSizesCommand(CLI::App& telemetry, CommandContext& ctx) {
  auto* sizes = telemetry.add_subcommand(
      "sizes", "Where a run.mcap's bytes go, per topic (its records compressed alone, zstd -6)");
  auto run = std::make_shared<std::string>();
  sizes->add_option("run", *run, "Run folder (or its run.mcap)")->required();
  sizes->callback([&ctx, run] {
    const auto file = mcapOf(*run);
    auto s = core::measureTelemetryMcap(file);
    if (!s) {
      std::cerr << "periscope telemetry sizes: " << s.error().message << "\n";
      ctx.exit_code = kExitRuntimeFailure;
      return;
    }
    printSizes(file, *s);
  });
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
    // Each file of the run: a killed run that had rotated leaves only its last one open.
    for (const auto& file : core::telemetryMcapParts(mcapOf(*run))) repairOne(file, ctx);
  });
  addSizesCommand(*cmd, ctx);
}

}  // namespace periscope::app
