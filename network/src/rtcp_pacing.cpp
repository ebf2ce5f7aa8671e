// network/src/rtcp_pacing.cpp — the headset's RTCP bandwidth and minimum interval.
#include "network/src/rtcp_pacing.h"

namespace periscope::network::detail {

RtcpPacing headsetRtcpPacing() {
  // A NACK (retransmission) expires when the jitter buffer would no longer wait for the packet.
  // At 20000 bit/s the session's three members (the node's media and RTX SSRCs, the headset)
  // spaced its ~80-byte reports 128 ms apart, and the NACKs for every loss after the first in
  // an interval went out together at its end: 60-130 ms late, long enough for the jitter
  // buffer to give up on a packet whose resend was on its way. A key frame request (PLI) waits
  // the same way: at 4000 bit/s (once the setting without retransmission) reports went ~0.4 s
  // apart and h264 over RTP without RTX froze up to 653 ms (28 freezes over 200 ms a minute)
  // against 149 ms (none) at this rate. At 300000 bit/s the 15 ms minimum rules (by RFC 3550's
  // formula, for reports up to ~100 bytes): the reports then use their size per 15 ms, ~50
  // kbit/s, about 2 % of an h264 stream.
  return {300000.0, 15.0};
}

}  // namespace periscope::network::detail
