// core/src/telemetry_sink.h — where the telemetry writer thread puts rows: one MCAP file
// (mcap/mcap_sink.h) or, deprecated, one CSV file per stream (csv_sink.h).
//
// Threads: addStream on the set-up thread and everything else on the writer thread, always
// under TelemetryWriter's mutex. A sink that fails (disk full, file too big) records nothing
// more and says why in failure(); the run goes on.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/result.h"
#include "core/telemetry.h"

namespace periscope::core {

class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;

  // Stream `index` (0, 1, ... in registration order) before its first row.
  virtual Status addStream(std::size_t index, const std::string& name,
                           const std::vector<std::string>& columns) = 0;
  virtual void write(std::size_t index, const TelemetryRow& row) = 0;
  // After each drain: lets a sink end a chunk or flush on its own clock.
  virtual void afterDrain(TimestampNs now_ns) = 0;
  // Everything written so far handed to the OS.
  virtual void flush() = 0;
  virtual void writeRunConfig(const std::string& toml) = 0;
  virtual void writeMetadata(const std::string& name,
                             const std::map<std::string, std::string>& values) = 0;
  // Writes the summary (per-stream counts) and closes the files.
  virtual void close(const std::vector<TelemetryStreamStats>& stats) = 0;

  // Rows of stream `index` that reached the file.
  virtual std::uint64_t written(std::size_t index) const = 0;
  virtual std::uint64_t bytesWritten() const = 0;
  // The first failure (names the file and the cause), empty while there is none.
  virtual const std::string& failure() const = 0;
};

}  // namespace periscope::core
