// audio/audio_telemetry.h — the audio.csv record (columns fixed by docs/telemetry.md).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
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
  // What the block sizes (and, split, the bridge fill) add up to: a figure from the settings,
  // not a measurement; the real round trip is about half of it on JACK.
  double configured_buffering_ms = 0.0;
  double peak_left_db = -120.0;
  double peak_right_db = -120.0;
  // The round trip measured through a loopback (AudioSupervisor::setMeasuredLatencyMs); NaN
  // (written "nan") when nothing was measured.
  double measured_latency_ms = std::numeric_limits<double>::quiet_NaN();
  // audio.input = "network" (else 0, 0, 0 and nan): the stream's state, the packets its jitter
  // buffer gave up on, and capture (node clock, through the shared clock) -> delivery here.
  bool stream_playing = false;
  bool stream_stalled = false;
  std::uint64_t stream_lost_count = 0;
  double stream_delay_ms = std::numeric_limits<double>::quiet_NaN();

  static constexpr std::array<std::string_view, 13> kColumns{"time_ns",
                                                             "fill_frames",
                                                             "ratio",
                                                             "underrun_count",
                                                             "overrun_count",
                                                             "configured_buffering_ms",
                                                             "peak_left_db",
                                                             "peak_right_db",
                                                             "measured_latency_ms",
                                                             "stream_playing_flag",
                                                             "stream_stalled_flag",
                                                             "stream_lost_count",
                                                             "stream_delay_ms"};
  std::array<core::TelemetryValue, 13> row() const {
    return {time_ns,        fill_frames,    ratio,
            underrun_count, overrun_count,  configured_buffering_ms,
            peak_left_db,   peak_right_db,  measured_latency_ms,
            stream_playing, stream_stalled, stream_lost_count,
            stream_delay_ms};
  }
};

}  // namespace periscope::audio
