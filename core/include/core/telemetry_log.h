// core/telemetry_log.h — a run's recorded telemetry read back (run.mcap), exported as the CSV
// files telemetry.format = "csv" writes, and repaired after a crash.
//
// Reading trusts nothing in the file: a cut-off or damaged file gives every message before the
// damage, and `problems` says what was skipped.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"
#include "core/telemetry.h"

namespace periscope::core {

// One stream, as its producer pushed it: the same columns, one row per record.
struct TelemetryTable {
  std::string stream;
  std::string topic;
  std::vector<std::string> columns;
  std::vector<std::vector<TelemetryValue>> rows;
};

struct TelemetryLog {
  std::vector<TelemetryTable> tables;  // in channel order
  std::map<std::string, std::map<std::string, std::string>> metadata;
  std::string run_config_toml;  // /run/config, empty if the run had none
  bool complete = false;        // false: no summary (the run was killed); see problems
  std::vector<std::string> problems;

  const TelemetryTable* table(std::string_view stream) const;
};

Result<TelemetryLog> readTelemetryMcap(const std::filesystem::path& file);

// `<directory>/<stream>.csv` for every table (integers in full, reals to 9 significant digits,
// as the CSV writer has them) and telemetry_summary.csv when the log has its summary.
Status exportTelemetryCsv(const TelemetryLog& log, const std::filesystem::path& directory);

struct TelemetryRepair {
  bool was_complete = false;        // nothing to do
  std::uint64_t kept_bytes = 0;     // the readable data section kept
  std::uint64_t dropped_bytes = 0;  // a cut-off record after it
  std::uint64_t messages = 0, chunks = 0;
  std::vector<std::string> problems;
};

// Gives a run.mcap that has no summary (a killed run) its Data End, summary and footer: cuts
// the file after its last whole record and indexes what is before it.
Result<TelemetryRepair> repairTelemetryMcap(const std::filesystem::path& file);

}  // namespace periscope::core
