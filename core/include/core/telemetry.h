// core/telemetry.h — non-blocking typed telemetry records, written to one MCAP file per run
// (`<dir>/run.mcap`, docs/telemetry.md) or, deprecated, one CSV file per stream.
//
// Threads: any thread may push to a stream; push never blocks, locks or allocates (a bounded
// lock-free queue; a full queue drops the record and counts it). One writer thread owned by
// TelemetryWriter drains every stream into the file. Destroying the writer (normal exit, or the
// cooperative exit after SIGINT/SIGTERM, see stop_signal.h) writes every accepted record, then
// the accepted/dropped/written counts per stream (MCAP metadata `telemetry_summary`, or
// `telemetry_summary.csv`).
//
// A write that fails (disk full, file size limit) stops the recording, not the run: the writer
// logs one error and recordingFailure() says why, for the HUD.
//
// Ownership: TelemetryWriter owns its streams; a TelemetryStream& stays valid until the writer
// is destroyed. Register streams during set-up, before producers start.
//
// Column names carry their unit (`capture_ns`, `latency_ms`, `frame_index`), so the header row
// is the unit documentation.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace periscope::core {

constexpr std::size_t kMaxTelemetryColumns = 24;

// One cell: an integer (timestamps, counters) or a real number.
struct TelemetryValue {
  enum class Kind : std::uint8_t { kInt, kReal } kind = Kind::kInt;
  union {
    std::int64_t i;
    double r;
  };
  TelemetryValue() : i(0) {}
  TelemetryValue(std::int64_t v) : kind(Kind::kInt), i(v) {}   // NOLINT: implicit by design
  TelemetryValue(int v) : kind(Kind::kInt), i(v) {}            // NOLINT
  TelemetryValue(std::uint32_t v) : kind(Kind::kInt), i(v) {}  // NOLINT
  TelemetryValue(std::uint64_t v) : kind(Kind::kInt), i(static_cast<std::int64_t>(v)) {}  // NOLINT
  TelemetryValue(bool v) : kind(Kind::kInt), i(v ? 1 : 0) {}                              // NOLINT
  TelemetryValue(double v) : kind(Kind::kReal), r(v) {}                                   // NOLINT
  TelemetryValue(float v) : kind(Kind::kReal), r(v) {}                                    // NOLINT
};

struct TelemetryRow {
  std::uint8_t count = 0;
  std::array<TelemetryValue, kMaxTelemetryColumns> values{};
};

struct TelemetryStreamStats {
  std::string name;
  std::uint64_t accepted = 0;  // pushes that returned true
  std::uint64_t dropped = 0;   // pushes refused because the queue was full
  std::uint64_t written = 0;   // rows on disk
};

class TelemetryWriter;

class TelemetryStream {
 public:
  // Any thread; never blocks. The number of values must equal the number of columns (a
  // programmer error otherwise: asserted, and the record is dropped in release builds).
  // Returns false if the record was dropped.
  bool push(std::initializer_list<TelemetryValue> values);
  bool push(std::span<const TelemetryValue> values);

  template <class Record>
  bool pushRecord(const Record& r) {
    const auto row = r.row();
    return push(std::span<const TelemetryValue>(row.data(), row.size()));
  }

  const std::string& name() const { return name_; }
  std::size_t columnCount() const { return columns_.size(); }
  std::uint64_t accepted() const { return accepted_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  ~TelemetryStream();
  TelemetryStream(const TelemetryStream&) = delete;
  TelemetryStream& operator=(const TelemetryStream&) = delete;

 private:
  friend class TelemetryWriter;
  struct Queue;
  TelemetryStream(std::string name, std::vector<std::string> columns, std::size_t capacity);

  std::string name_;
  std::vector<std::string> columns_;
  std::unique_ptr<Queue> queue_;
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

enum class TelemetryFormat : std::uint8_t { kMcap, kCsv };

struct TelemetryOptions {
  std::size_t queue_capacity_records = 8192;  // per stream
  int drain_period_ms = 5;                    // how often the writer thread wakes
  TelemetryFormat format = TelemetryFormat::kMcap;
  int chunk_period_ms = 1000;  // MCAP: a chunk per period; a killed run loses at most one
  int zstd_level = 6;          // MCAP chunk compression
  // MCAP: /tf and the /3d poses (Foxglove's 3D panel) at this rate; 0: not written.
  int foxglove_rate_hz = 30;
  // MCAP: no file over this size; past it the run goes on in run-0001.mcap, ... 0: no limit.
  std::uint64_t max_run_bytes = 0;
  // MCAP: below this much free space on the file system the recording stops (the file is
  // finished first, complete); 0: no guard.
  std::uint64_t min_free_bytes = 0;
};

// True while a TelemetryWriter holds `directory` (its flock), in this process or another.
bool telemetryFolderInUse(const std::filesystem::path& directory);

// The smallest max_run_bytes: a file holds every schema and at least one chunk.
inline constexpr std::uint64_t kMinRunBytes = 1'000'000;

// The MCAP file of a run, in its telemetry directory.
inline constexpr std::string_view kTelemetryMcapFile = "run.mcap";

class TelemetryWriter {
 public:
  // Creates `directory` (and parents) and holds a lock on it (flock) while the writer lives,
  // so `periscope runs prune` can tell a run being written. Errors name the directory and the
  // OS reason; a directory another writer holds is refused.
  static Result<std::unique_ptr<TelemetryWriter>> open(const std::filesystem::path& directory,
                                                       TelemetryOptions options = {});
  ~TelemetryWriter();  // drains every accepted record, writes the summary, closes the files
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  // Set-up thread. Creates `<directory>/<name>.csv` with its header row. Returns the existing
  // stream if `name` is already registered with the same columns; an error otherwise or if the
  // file cannot be created.
  Result<TelemetryStream*> addStream(std::string_view name,
                                     std::span<const std::string_view> columns);
  Result<TelemetryStream*> addStream(std::string_view name,
                                     std::initializer_list<std::string_view> columns) {
    return addStream(name, std::span<const std::string_view>(columns.begin(), columns.size()));
  }
  template <class Record>
  Result<TelemetryStream*> addStream(std::string_view name) {
    return addStream(
        name, std::span<const std::string_view>(Record::kColumns.data(), Record::kColumns.size()));
  }

  // Blocks until every record accepted before the call is written and flushed to the OS.
  void flush();

  // The effective configuration (TOML), once, on /run/config; and named key-value metadata
  // (MCAP only; the CSV format ignores both).
  void writeRunConfig(const std::string& toml);
  void writeMetadata(const std::string& name, const std::map<std::string, std::string>& values);

  std::vector<TelemetryStreamStats> stats() const;
  // Bytes that reached the file(s) so far.
  std::uint64_t bytesWritten() const;
  // Any thread: empty while recording; after a write failure, the sentence that says why
  // (which file, and "the disk is full (ENOSPC)" or the like). Nothing is recorded after it.
  std::string recordingFailure() const;
  const std::filesystem::path& directory() const { return directory_; }

 private:
  struct Impl;
  explicit TelemetryWriter(std::filesystem::path directory, TelemetryOptions options);
  std::filesystem::path directory_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::core
