// network/network_telemetry.h — the `network.csv` record (docs/telemetry.md): the headset's
// view of the stream and the shared clock, ten times a second.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "core/clock.h"
#include "core/telemetry.h"

namespace periscope::network {

struct NetworkRecord {
  static constexpr std::array<std::string_view, 10> kColumns{
      "time_ns",      "clock_synced_flag",     "clock_offset_ns",       "clock_uncertainty_ns",
      "clock_rtt_ns", "frames_received_count", "foreign_dropped_count", "packets_lost_count",
      "stalled_flag", "last_frame_age_ms"};
  core::TimestampNs time_ns = 0;
  bool clock_synced = false;
  core::DurationNs clock_offset_ns = 0;  // node core::Clock minus headset core::Clock
  core::DurationNs clock_uncertainty_ns = 0;
  core::DurationNs clock_rtt_ns = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t foreign_dropped = 0;  // packets from anyone but the configured node
  std::uint64_t packets_lost = 0;     // RTP packets the jitter buffer gave up on
  bool stalled = false;
  double last_frame_age_ms = -1;  // -1: no frame yet

  std::array<core::TelemetryValue, 10> row() const {
    return {time_ns,      clock_synced,     clock_offset_ns, clock_uncertainty_ns,
            clock_rtt_ns, frames_received,  foreign_dropped, packets_lost,
            stalled,      last_frame_age_ms};
  }
};

}  // namespace periscope::network
