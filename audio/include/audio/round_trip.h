// audio/round_trip.h — measured round-trip delay: play the chirp, record it back, correlate.
//
// Opens the configured device as one full-duplex stream (input and output must be one device:
// the delay is then counted in that stream's own frames, exact to the sample, with no
// timestamps involved and no trust in Pa_GetStreamInfo). Something outside must loop the
// output back to the input: a cable, or JACK connections made in `after_start` (the callback
// stays silent until it returns, so connections can be made without a race).
#pragma once

#include <functional>

#include "audio/audio_config.h"
#include "audio/delay_estimate.h"
#include "core/result.h"

namespace periscope::audio {

struct RoundTripOptions {
  double max_delay_ms = 200.0;
  std::function<core::Status()> after_start;  // e.g. connect a JACK loopback; may be empty
};

struct RoundTripReport {
  DelayEstimate left;  // left reference found in the left recording
  DelayEstimate right;
  DelayEstimate left_in_right;  // left reference found in the right recording (mapping check)
  double sample_rate_hz = 0.0;
  int frames_per_callback = 0;  // as seen by the callback
  double delayMs() const { return 1e3 * left.delay_frames / sample_rate_hz; }
  bool channelsMapped() const {  // left came back on left, right on right
    return left.found && right.found && left.peak > left_in_right.peak;
  }
};

core::Result<RoundTripReport> measureRoundTrip(const AudioConfig& config,
                                               const RoundTripOptions& options);

}  // namespace periscope::audio
