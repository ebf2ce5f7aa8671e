// network/src/rtcp_pacing.h — how often the headset's RTCP session may send feedback.
#pragma once

namespace periscope::network::detail {

// How often the headset's RTCP session may report (receiver reports, NACKs, PLIs): rtpsession's
// rtcp-fraction, whose unit is bits per second, and its rtcp-min-interval. RFC 3550 spaces
// reports 8 * size_bytes * members / (0.75 * bandwidth) apart (receivers get 3/4), at least
// the minimum; AVPF lets one early report into each interval, so a NACK after the first waits
// up to an interval.
struct RtcpPacing {
  double bandwidth_bits_per_s = 0;
  double min_interval_ms = 0;
};
RtcpPacing headsetRtcpPacing();

}  // namespace periscope::network::detail
