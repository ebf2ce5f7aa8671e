// network/src/clock_estimate.h — the node-clock offset from the follower's time observations,
// and when it is good enough to stamp frames with (internal header).
//
// GstNetClientClock asks the node four times 20 ms apart, then once a second. On a busy machine
// the first reply can come after a round trip of hundreds of ms, so its offset is only good to
// half that: frames stamped with it carried capture times 141 ms off (seen in a loaded suite run).
// The estimate is therefore not called synchronised until one observation is good to
// kLockUncertaintyNs or the first burst is in, and then uses the best of what it has.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>

#include "core/clock.h"
#include "network/shared_clock.h"

namespace periscope::network::detail {

// One time observation: node time `remote_ns` seen at headset time `local_ns` (the middle of
// the request's round trip), good to +- rtt_ns / 2.
struct ClockObservation {
  core::TimestampNs local_ns = 0;
  core::TimestampNs remote_ns = 0;
  core::DurationNs rtt_ns = 0;
};

// The newest few observations suffice: both clocks tick at the same rate to tens of ppm.
inline constexpr std::size_t kClockObservations = 8;
// GstNetClientClock's quick start: this many observations 20 ms apart before it slows down.
inline constexpr std::size_t kClockBurstObservations = 4;
// An observation this good locks at once (the clock goal is 1 ms; loopback and a LAN give
// tens of microseconds).
inline constexpr core::DurationNs kLockUncertaintyNs = core::kNsPerMs / 2;

// The ring of the newest kClockObservations and how many were ever seen.
struct ClockObservations {
  std::array<ClockObservation, kClockObservations> ring{};
  std::size_t count = 0;

  void add(const ClockObservation& o) { ring[count++ % kClockObservations] = o; }
};

// The offset of the observation with the shortest round trip among the newest (the NTP
// clock-filter rule); synchronised once one is within kLockUncertaintyNs or the burst is in.
inline ClockEstimate estimateFrom(const ClockObservations& obs, core::DurationNs rtt_average_ns) {
  ClockEstimate e;
  if (obs.count == 0) return e;
  const std::size_t n = std::min(obs.count, kClockObservations);
  const ClockObservation* best = &obs.ring[0];
  for (std::size_t i = 1; i < n; ++i)
    if (obs.ring[i].rtt_ns < best->rtt_ns) best = &obs.ring[i];
  e.offset_ns = best->remote_ns - best->local_ns;
  e.uncertainty_ns = best->rtt_ns / 2;
  e.rtt_ns = rtt_average_ns;
  e.synchronised = e.uncertainty_ns <= kLockUncertaintyNs || obs.count >= kClockBurstObservations;
  return e;
}

}  // namespace periscope::network::detail
