// audio/audio_telemetry.h — the audio.csv record (columns fixed by docs/telemetry.md).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "core/clock.h"
#include "core/telemetry.h"

namespace periscope::audio {

struct AudioStatusRecord {
  core::TimestampNs time_ns = 0;
  double fill_frames = 0.0;  // split streams: bridge fill; duplex: 0
  double ratio = 1.0;        // resampling ratio, 1 = nominal (duplex: always 1)
  std::uint64_t underrun_count = 0;
  std::uint64_t overrun_count = 0;
  double latency_ms = 0.0;  // measured round trip when known, else the buffering estimate
  double peak_left_db = -120.0;
  double peak_right_db = -120.0;

  static constexpr std::array<std::string_view, 8> kColumns{
      "time_ns",       "fill_frames", "ratio",        "underrun_count",
      "overrun_count", "latency_ms",  "peak_left_db", "peak_right_db"};
  std::array<core::TelemetryValue, 8> row() const {
    return {time_ns,       fill_frames, ratio,        underrun_count,
            overrun_count, latency_ms,  peak_left_db, peak_right_db};
  }
};

}  // namespace periscope::audio
