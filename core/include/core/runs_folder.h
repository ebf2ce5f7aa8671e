// core/runs_folder.h — the runs folder (`periscope runs list | prune`): which of its
// folders are runs, how big and how old each is, and removing old ones — never one that a
// running `periscope run` is writing (it holds the folder's lock: core/telemetry.h).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::core {

struct StoredRun {
  std::filesystem::path path;
  std::uint64_t bytes = 0;
  std::size_t mcap_files = 0;  // run.mcap and the files it rotated into
  std::size_t csv_files = 0;   // the deprecated format's
  // Its newest file's modification time: when the run last wrote.
  std::filesystem::file_time_type last_written = std::filesystem::file_time_type::min();
  bool in_use = false;    // a writer holds it now
  bool complete = false;  // every MCAP file ends in its footer (CSV runs: always)
};

// The runs in `runs_dir`, oldest first: its folders (not links) that hold run.mcap or a run's
// CSV files. An error if `runs_dir` cannot be read.
Result<std::vector<StoredRun>> listRunFolders(const std::filesystem::path& runs_dir);

struct PruneRequest {
  std::optional<std::size_t> keep;                 // keep the newest N
  std::optional<std::chrono::seconds> older_than;  // remove what last wrote before now - D
  std::filesystem::file_time_type now = std::filesystem::file_time_type::clock::now();
  bool dry_run = false;
};

struct PruneResult {
  std::vector<std::filesystem::path> removed;  // (or, dry run, that would be)
  std::vector<std::string> refused;            // in use, or could not be removed: why
  std::uint64_t freed_bytes = 0;
};

PruneResult pruneRunFolders(const std::filesystem::path& runs_dir,
                            const std::vector<StoredRun>& runs, const PruneRequest& request);

// "30d", "12h", "90m", "45s" (a whole number and a unit); an error naming the text otherwise.
Result<std::chrono::seconds> parseAge(const std::string& text);

}  // namespace periscope::core
