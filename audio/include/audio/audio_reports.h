// audio/audio_reports.h — `periscope audio`'s work apart from its command line: the round trip
// measured (over an optional JACK loopback) and printed, an offline WAV run's summary, and the
// live passthrough watched for a while, its chosen latency said once and its state each second.
//
// Threads: the caller's; watchPassthrough() only reads the supervisor's state (its own thread
// runs the streams).
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

#include "audio/audio_config.h"
#include "audio/passthrough.h"
#include "audio/round_trip.h"
#include "audio/supervisor.h"
#include "audio/wav_process.h"
#include "core/result.h"

namespace periscope::audio {

// The round trip of `c`'s devices; with `jack_loopback` a JACK patchbay first connects the
// output ports to the input ports. Errors: the patchbay, or the measurement's.
core::Result<RoundTripReport> measureRoundTripLooped(const AudioConfig& c, bool jack_loopback);

// "round trip: X ms (...)", each channel's delay, peak and peak/sidelobe, and the mapping check.
std::string formatRoundTrip(const RoundTripReport& r);
// "N frames at R Hz -> OUT (last block peak L / R dBFS)".
std::string formatWavProcess(const WavProcessReport& r, const std::string& out_path);
// "latency: device X ms (auto)[, bridge target Y ms ...]; summary".
std::string formatLatencyChoice(const PassthroughStatus& s);
// "audio: peak L/R dBFS, fill, ratio, underruns, overruns, configured buffering".
std::string formatPassthroughStatus(const PassthroughStatus& s);

// Watches `supervisor` for `seconds` (0: until core::stopRequested()): once a second, the
// latency choice to `out` the first time the passthrough runs, and its status line to `log`.
void watchPassthrough(const AudioSupervisor& supervisor, double seconds, std::ostream& out,
                      const std::function<void(const std::string&)>& log);

}  // namespace periscope::audio
