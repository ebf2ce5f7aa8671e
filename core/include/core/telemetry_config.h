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
  std::string format = "mcap";  // "mcap" | "csv" (deprecated)

  TelemetryOptions options() const {
    TelemetryOptions o;
    o.queue_capacity_records = static_cast<std::size_t>(queue_capacity_records);
    o.drain_period_ms = drain_period_ms;
    o.format = format == "csv" ? TelemetryFormat::kCsv : TelemetryFormat::kMcap;
    return o;
  }
};

void bindTelemetryConfig(ConfigBinder& b, TelemetryConfig& c);

}  // namespace periscope::core
