// core/capture_telemetry.h — the `capture.csv` record (docs/telemetry.md): one per frame
// published into a FrameMailbox.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "core/clock.h"
#include "core/telemetry.h"

namespace periscope::core {

struct CaptureRecord {
  static constexpr std::array<std::string_view, 4> kColumns{"seq_index", "capture_ns", "publish_ns",
                                                            "dropped_count"};
  std::int64_t seq_index = 0;
  TimestampNs capture_ns = 0;
  TimestampNs publish_ns = 0;
  std::uint64_t dropped_count = 0;  // frames the mailbox replaced before they were taken, so far

  std::array<TelemetryValue, 4> row() const {
    return {seq_index, capture_ns, publish_ns, dropped_count};
  }
};

}  // namespace periscope::core
