// analysis/src/interpolation.h — linear interpolation onto another time base (thesis eq. 3, §4.6).
//
// Logs from asynchronous machines never share sample times; the follower is interpolated onto
// the reference's (possibly uneven) times, over the interval where both have data.
#pragma once

#include <span>
#include <vector>

#include "analysis/trace.h"
#include "core/pose.h"
#include "core/result.h"

namespace periscope::analysis {

// y(t) for each t in `query_s` from samples (time_s, value) by y = y1 + (t − t1)(y2 − y1)/(t2 −
// t1). time_s must be strictly increasing with at least two samples; every query must lie inside
// [time_s.front(), time_s.back()]. Errors say which precondition failed.
core::Result<std::vector<double>> interpolateLinear(std::span<const double> time_s,
                                                    std::span<const double> value,
                                                    std::span<const double> query_s);

// Poses at `times_ns` (each inside the poses' span; poses strictly increasing in time):
// linear in position, shortest-path slerp in orientation (core::interpolate).
core::Result<std::vector<core::Pose>> interpolatePoses(std::span<const core::Pose> poses,
                                                       std::span<const core::TimestampNs> times_ns);

// The reference times that lie inside the follower's time span.
std::vector<double> overlappingTimes(std::span<const double> reference_s,
                                     std::span<const double> follower_s);

// Every axis of `trace` at `query_s` (inside its span).
core::Result<PoseTrace> resampleTrace(const PoseTrace& trace, std::span<const double> query_s);

// start_s, start_s + 1/rate_hz, ... up to end_s: the uniform grid the delay estimate needs.
std::vector<double> uniformTimes(double start_s, double end_s, double rate_hz);

}  // namespace periscope::analysis
