// core/src/mcap/mcap_sink.h — the telemetry sink that writes `<dir>/run.mcap` (and, past
// max_file_bytes, run-0001.mcap ...: mcap_parts.h): one channel per stream
// (telemetry_messages.h), /tf frame transforms and /3d poses for Foxglove's 3D view of the head
// and the arm's camera, /run/config at the start of each file, and the telemetry summary as
// metadata at close. A chunk is closed every `chunk_period_ns` of the writer's clock, so a
// killed run loses at most that much.
#pragma once

#include <filesystem>
#include <memory>

#include "core/result.h"
#include "core/src/telemetry_sink.h"

namespace periscope::core::mcap {

struct McapSinkOptions {
  TimestampNs chunk_period_ns = 1'000'000'000;
  int zstd_level = 6;
  // Each /tf frame and /3d pose at most this often (the 3D view needs no 500 Hz; the plots
  // have every sample on the streams' own topics); 0: none.
  TimestampNs transform_period_ns = 33'333'333;
  std::uint64_t max_file_bytes = 0;  // rotate past this; 0: one file
  std::uint64_t min_free_bytes = 0;  // stop recording below this much free; 0: no guard
};

Result<std::unique_ptr<TelemetrySink>> makeMcapSink(const std::filesystem::path& directory,
                                                    McapSinkOptions options = {});

}  // namespace periscope::core::mcap
