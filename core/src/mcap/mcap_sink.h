// core/src/mcap/mcap_sink.h — the telemetry sink that writes `<dir>/run.mcap`: one channel per
// stream (telemetry_messages.h), /tf frame transforms for a 3D view of the head and the arm's
// camera, /run/config once, and the telemetry summary as metadata at close. A chunk is closed
// every `chunk_period_ns` of the writer's clock, so a killed run loses at most that much.
#pragma once

#include <filesystem>
#include <memory>

#include "core/result.h"
#include "core/src/telemetry_sink.h"

namespace periscope::core::mcap {

struct McapSinkOptions {
  TimestampNs chunk_period_ns = 1'000'000'000;
  int zstd_level = 6;
  // Each /tf frame at most this often (the 3D view needs no 500 Hz; the plots have all).
  TimestampNs transform_period_ns = 20'000'000;
};

Result<std::unique_ptr<TelemetrySink>> makeMcapSink(const std::filesystem::path& file,
                                                    McapSinkOptions options = {});

}  // namespace periscope::core::mcap
