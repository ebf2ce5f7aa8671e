// audio/src/latency_search.h — picks the lowest candidate latency that runs clean (pure search).
//
// The "auto" latency (audio.target_latency_ms = 0, audio.bridge_target_ms = 0) is found by
// trying candidates from low to high and keeping the first whose trial shows no underrun or
// overrun. The trial itself (run the streams for a window, count xruns) belongs to the backend;
// this file only holds the order, the bound on the number of trials and the fallback, so it can
// be tested without a device.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace periscope::audio {

struct LatencyTrial {
  bool ran = false;  // callbacks arrived during the window (a stalled stream is not clean)
  std::uint64_t underruns = 0;
  std::uint64_t overruns = 0;
  bool clean() const { return ran && underruns == 0 && overruns == 0; }
};

struct LatencySearchResult {
  std::size_t chosen = 0;  // index into the candidates
  bool clean = false;      // false: none ran clean within max_trials; chosen is then the last one
  std::size_t tried = 0;
  std::string summary;  // "2.67 ms: 3 underruns, 3.00 ms: clean"
};

// Tries candidates_ms in the order given (ascending) until one is clean or max_trials have run.
// Requires a non-empty candidate list and max_trials >= 1.
LatencySearchResult searchLowestClean(std::span<const double> candidates_ms, std::size_t max_trials,
                                      const std::function<LatencyTrial(double)>& trial);

// The ladder of bridge targets (ms) to try for frames of `floor_frames` at `rate_hz`: the floor
// itself (one input plus one output block: less cannot work), then the steps of
// kBridgeLadderMs above it, up to max_ms.
std::vector<double> bridgeLadderMs(double floor_frames, double rate_hz, double max_ms);
// Suggested device latencies (ms) to try for a host API that honours them (ALSA): the steps
// of kDeviceLadderMs from the lowest up to max_ms, with the device's default low latency
// included.
std::vector<double> deviceLadderMs(double default_low_ms, double max_ms);

}  // namespace periscope::audio
