// core/telemetry_config.h — the [telemetry] section: where and how records are written.
#pragma once

#include <string>

#include "core/config.h"
#include "core/telemetry.h"

namespace periscope::core {

struct TelemetryConfig {
  bool enabled = true;
  // Created if missing; "<date-time>" in it becomes the run's start time, so each run gets its
  // own folder (app/src/run/run_folder.h), and latest_link is pointed at that folder.
  std::string directory = "runs/<date-time>";
  std::string latest_link = "runs/latest";     // empty: no link
  std::int64_t queue_capacity_records = 8192;  // per stream; a full queue drops and counts
  int drain_period_ms = 5;
  std::string format = "mcap";      // "mcap" | "csv" (deprecated)
  int foxglove_rate_hz = 30;        // /tf and /3d/* in run.mcap; 0: none
  std::int64_t max_run_bytes = 0;   // rotate run.mcap to run-0001.mcap ... past this; 0: never
  std::int64_t min_free_bytes = 0;  // stop recording below this much free space; 0: no guard

  TelemetryOptions options() const {
    TelemetryOptions o;
    o.queue_capacity_records = static_cast<std::size_t>(queue_capacity_records);
    o.drain_period_ms = drain_period_ms;
    o.format = format == "csv" ? TelemetryFormat::kCsv : TelemetryFormat::kMcap;
    o.foxglove_rate_hz = foxglove_rate_hz;
    o.max_run_bytes = static_cast<std::uint64_t>(max_run_bytes);
    o.min_free_bytes = static_cast<std::uint64_t>(min_free_bytes);
    return o;
  }
};

void bindTelemetryConfig(ConfigBinder& b, TelemetryConfig& c);
// Rules between values: a size limit too small to hold a file's schemas and one chunk.
void validate(const TelemetryConfig& c, ConfigErrors& errors);

}  // namespace periscope::core
