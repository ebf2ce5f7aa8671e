// app/src/cmd_runs.cpp — `periscope runs list | prune`: the runs folder at a glance, and old
// runs removed so that a shift's recordings fit (never the one a running periscope writes).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "app/src/commands.h"
#include "core/runs_folder.h"

namespace periscope::app {
namespace {
namespace fs = std::filesystem;

// The folder the runs go to: telemetry.directory's parent ("runs/<date-time>" gives "runs").
fs::path defaultRunsFolder(CommandContext& ctx) {
  auto loaded = ctx.loadConfig();
  const fs::path p(loaded ? loaded->config.telemetry.directory : "runs/<date-time>");
  return p.has_parent_path() ? p.parent_path() : fs::path(".");
}

std::string ageText(fs::file_time_type last, fs::file_time_type now) {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(now - last).count();
  char buf[32];
  if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min", static_cast<long long>(s / 60));
  } else if (s < 86400 * 2) {
    std::snprintf(buf, sizeof buf, "%.1f h", static_cast<double>(s) / 3600.0);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f d", static_cast<double>(s) / 86400.0);
  }
  return buf;
}

void printRuns(const std::vector<core::StoredRun>& runs) {
  const auto now = fs::file_time_type::clock::now();
  std::uint64_t total = 0;
  std::printf("%-32s %12s %6s %10s  %s\n", "run", "bytes", "files", "age", "state");
  for (const auto& r : runs) {
    const char* state = r.in_use ? "being written" : r.complete ? "complete" : "cut off (repair)";
    std::printf("%-32s %12llu %6zu %10s  %s\n", r.path.filename().string().c_str(),
                static_cast<unsigned long long>(r.bytes), r.mcap_files + r.csv_files,
                ageText(r.last_written, now).c_str(), state);
    total += r.bytes;
  }
  std::printf("%zu runs, %llu bytes\n", runs.size(), static_cast<unsigned long long>(total));
}

struct PruneOptions {
  std::string dir;
  std::size_t keep = 0;
  std::string older_than;
  bool dry_run = false;
};

void prune(CommandContext& ctx, const PruneOptions& o, bool keep_given) {
  const fs::path dir = o.dir.empty() ? defaultRunsFolder(ctx) : fs::path(o.dir);
  core::PruneRequest q;
  q.dry_run = o.dry_run;
  if (keep_given) q.keep = o.keep;
  if (!o.older_than.empty()) {
    auto age = core::parseAge(o.older_than);
    if (!age) {
      std::cerr << "periscope runs prune: --older-than: " << age.error().message << "\n";
      ctx.exit_code = kExitUsage;
      return;
    }
    q.older_than = *age;
  }
  auto runs = core::listRunFolders(dir);
  if (!runs) {
    std::cerr << "periscope runs prune: " << runs.error().message << "\n";
    ctx.exit_code = kExitRuntimeFailure;
    return;
  }
  const core::PruneResult r = core::pruneRunFolders(dir, *runs, q);
  for (const auto& p : r.removed)
    std::cout << (o.dry_run ? "would remove " : "removed ") << p.string() << "\n";
  for (const auto& why : r.refused) std::cerr << "periscope runs prune: " << why << "\n";
  std::cout << (o.dry_run ? "would free " : "freed ") << r.freed_bytes << " bytes in "
            << r.removed.size() << " runs\n";
  if (!r.refused.empty()) ctx.exit_code = kExitRuntimeFailure;
}

}  // namespace

void addRunsCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand("runs", "The runs folder: list runs, prune old ones");
  cmd->require_subcommand(1);
  auto o = std::make_shared<PruneOptions>();
  auto* list = cmd->add_subcommand("list", "Each run: size, files, age, complete or not");
  list->add_option("dir", o->dir, "Runs folder (default: telemetry.directory's parent, runs/)");
  list->callback([&ctx, o] {
    const fs::path dir = o->dir.empty() ? defaultRunsFolder(ctx) : fs::path(o->dir);
    auto runs = core::listRunFolders(dir);
    if (!runs) {
      std::cerr << "periscope runs list: " << runs.error().message << "\n";
      ctx.exit_code = kExitRuntimeFailure;
      return;
    }
    printRuns(*runs);
  });
  auto* pr = cmd->add_subcommand(
      "prune", "Remove old runs (never one a running periscope is writing: that is refused)");
  pr->add_option("dir", o->dir, "Runs folder (default: telemetry.directory's parent, runs/)");
  auto* keep = pr->add_option("--keep", o->keep, "Keep the newest N runs, remove the others");
  auto* older = pr->add_option("--older-than", o->older_than,
                               "Remove runs that last wrote longer ago than this: 30d, 12h, 90m");
  keep->excludes(older);
  pr->add_flag("--dry-run", o->dry_run, "Say what would be removed, remove nothing");
  pr->callback([&ctx, o, keep, older] {
    if (keep->count() == 0 && older->count() == 0) {
      std::cerr << "periscope runs prune: say which runs go: --keep N or --older-than D\n";
      ctx.exit_code = kExitUsage;
      return;
    }
    prune(ctx, *o, keep->count() > 0);
  });
}

}  // namespace periscope::app
