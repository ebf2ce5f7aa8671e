// core/src/csv_sink.h — the deprecated CSV output (telemetry.format = "csv"): `<dir>/<stream>.csv`
// per stream and `telemetry_summary.csv`, every stdio call checked; rows count as written once
// a flush has put them on the file (once a second, and at close).
#pragma once

#include <filesystem>
#include <memory>

#include "core/src/telemetry_sink.h"

namespace periscope::core {

std::unique_ptr<TelemetrySink> makeCsvSink(std::filesystem::path directory);

// One row as the CSV files have it: integers in full, reals with 9 significant digits.
std::string formatCsvRow(std::span<const TelemetryValue> values);

}  // namespace periscope::core
