// network/src/rtcp_pacing.cpp — the headset's RTCP bandwidth and minimum interval.
#include "network/src/rtcp_pacing.h"

namespace periscope::network::detail {

RtcpPacing headsetRtcpPacing(bool retransmission) {
  // Without retransmission 4000 bit/s and 50 ms, which for two members spaces ~80-byte reports
  // ~0.4 s apart: a first key frame request goes at once (early), one soon after it waits for
  // the next report. A resend request (NACK) must go sooner: it expires when the jitter buffer
  // would no longer wait for the packet. At 20000 bit/s the session's three members (the
  // node's media and RTX SSRCs, the headset) spaced its ~80-byte reports 128 ms apart, and the
  // NACKs for every loss after the first in an interval went out together at its end: 60-130
  // ms late, long enough for the jitter buffer to give up on a packet whose resend was on its
  // way. At 300000 bit/s the 15 ms minimum rules (for reports of up to ~100 bytes): what the
  // reports use is their size per 15 ms, ~50 kbit/s, about 2 % of an h264 stream.
  if (retransmission) return {300000.0, 15.0};
  return {4000.0, 50.0};
}

}  // namespace periscope::network::detail
