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

// A run's MCAP files in order: a run folder, or its run.mcap, gives run.mcap and the files it
// rotated into (run-0001.mcap, run-0002.mcap ... while they exist); any other file itself.
std::vector<std::filesystem::path> telemetryMcapParts(const std::filesystem::path& path);

// Every part telemetryMcapParts names, read in order into one log (complete: every part is).
Result<TelemetryLog> readTelemetryMcap(const std::filesystem::path& path);

// `<directory>/<stream>.csv` for every table (integers in full, reals to 9 significant digits,
// as the CSV writer has them) and telemetry_summary.csv when the log has its summary.
Status exportTelemetryCsv(const TelemetryLog& log, const std::filesystem::path& directory);

// Where a run.mcap's bytes go, per topic: what `periscope telemetry sizes` prints.
struct TelemetryTopicSize {
  std::string topic;
  std::uint64_t messages = 0;
  std::uint64_t record_bytes = 0;  // Message records, uncompressed
  // The topic's records alone, zstd-compressed in one-second windows of log time at the file's
  // level (an estimate of its share of the chunks: the chunks compress all topics together).
  std::uint64_t compressed_bytes = 0;
  std::uint64_t index_bytes = 0;  // its Message Index records (16 bytes a message, uncompressed)
};

struct TelemetrySizes {
  std::uint64_t file_bytes = 0;
  std::uint64_t chunk_bytes = 0;           // Chunk records, as on the file
  std::uint64_t message_index_bytes = 0;   // Message Index records
  std::vector<TelemetryTopicSize> topics;  // in channel order
};

Result<TelemetrySizes> measureTelemetryMcap(const std::filesystem::path& file, int zstd_level = 6);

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
