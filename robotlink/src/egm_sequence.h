// robotlink/src/egm_sequence.h — classifies each EGM seqno: next, gap (missed), stale, new session.
//
// Pure value type, no I/O. Used by both ends of EGM: the sensor server for the robot's seqno,
// the virtual controller for the sensor's.
#pragma once

#include <cstdint>

#include "core/clock.h"

namespace periscope::robotlink {

enum class EgmSeqVerdict : std::uint8_t {
  kNewSession,  // first message, seqno 0 (the robot restarted EGM), a jump of more than a few
                // cycles either way, or after a silence: accept, start over
  kNext,        // exactly one after the last accepted
  kGap,         // ahead by 2..kMaxGap: accept, `missed` messages were lost
  kStale,       // equal to or a little behind the last accepted: reordered or duplicated, drop
};

class EgmSeqTracker {
 public:
  // A few 4 ms cycles: further back, or further ahead, is a new session, so one datagram with a
  // seqno far from the stream's can never make the real robot's next messages look stale.
  static constexpr std::int32_t kReorderWindow = 8;                 // further back: a new session
  static constexpr std::int32_t kMaxGap = 8;                        // further ahead: a new session
  static constexpr core::DurationNs kSessionGapNs = core::kNsPerS;  // silence: a new session

  EgmSeqVerdict observe(std::uint32_t seqno, core::TimestampNs now_ns, std::uint32_t& missed) {
    missed = 0;
    if (!started_ || now_ns - last_ns_ > kSessionGapNs) return accept(seqno, now_ns, true);
    const auto d = static_cast<std::int32_t>(seqno - last_);  // wraps correctly at 2^32
    // The robot numbers a new EGM session from 0 (abb_libegm treats it so): start over at once
    // instead of dropping the new session's first messages as reordered.
    if (seqno == 0 && d != 1) return accept(seqno, now_ns, true);
    if (d <= 0 && d > -kReorderWindow) return EgmSeqVerdict::kStale;
    if (d <= 0 || d > kMaxGap) return accept(seqno, now_ns, true);
    missed = static_cast<std::uint32_t>(d - 1);
    accept(seqno, now_ns, false);
    return d == 1 ? EgmSeqVerdict::kNext : EgmSeqVerdict::kGap;
  }

 private:
  EgmSeqVerdict accept(std::uint32_t seqno, core::TimestampNs now_ns, bool new_session) {
    started_ = true;
    last_ = seqno;
    last_ns_ = now_ns;
    return new_session ? EgmSeqVerdict::kNewSession : EgmSeqVerdict::kNext;
  }
  bool started_ = false;
  std::uint32_t last_ = 0;
  core::TimestampNs last_ns_ = 0;
};

}  // namespace periscope::robotlink
