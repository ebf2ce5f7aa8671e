// capture/pair/pair_source.h — two cameras, one per eye, combined into one side-by-side source.
//
// Implemented features:
//  [x] each eye's source runs on its own capture thread into its own mailbox
//  [x] a pairing thread matches frames by nearest capture time (a few frames of history per
//      eye), forms pairs no further apart than max_skew_ms, and reports the skew
//  [x] the pair's capture_ns is the older of the two (latency is never under-reported)
//  [x] either eye's no-signal state is the pair's, with the eye named in the reason
// The pairing thread polls the eye mailboxes every 0.5 ms, adding at most that to latency.
#pragma once

#include <memory>

#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct PairSkewStats {
  std::int64_t pairs = 0;
  std::int64_t unpaired = 0;          // frames dropped because no partner came close enough
  core::DurationNs last_skew_ns = 0;  // right capture_ns - left capture_ns
  core::DurationNs max_abs_skew_ns = 0;
};

class PairSource : public core::StereoSource {
 public:
  virtual PairSkewStats skewStats() const = 0;
};

// The eyes must deliver the same height and pixel format (checked per frame: a mismatch is
// a no-signal state). Errors: a null source or a non-positive max skew.
core::Result<std::unique_ptr<PairSource>> makePairSource(std::unique_ptr<core::StereoSource> left,
                                                         std::unique_ptr<core::StereoSource> right,
                                                         double max_skew_ms);

}  // namespace periscope::capture
