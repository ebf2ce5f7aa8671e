// core/clock.h — the process's one monotonic nanosecond clock; every stage's timestamps compare.
//
// Values are CLOCK_MONOTONIC nanoseconds (std::chrono::steady_clock on Linux), the same base as
// V4L2 buffer timestamps, PortAudio/JACK's monotonic time and EGL/GLX swap times, so no stage
// needs an offset. This is the only place that reads std::chrono::steady_clock.
#pragma once

#include <cstdint>

namespace periscope::core {

using TimestampNs = std::int64_t;  // CLOCK_MONOTONIC nanoseconds
using DurationNs = std::int64_t;

class Clock {
 public:
  static TimestampNs nowNs();
  // Blocks the calling thread until `deadline_ns` on this clock (returns at once if past).
  static void sleepUntilNs(TimestampNs deadline_ns);
};

constexpr DurationNs kNsPerUs = 1'000;
constexpr DurationNs kNsPerMs = 1'000'000;
constexpr DurationNs kNsPerS = 1'000'000'000;

constexpr double nsToMs(DurationNs ns) {
  return static_cast<double>(ns) / 1e6;
}
constexpr double nsToUs(DurationNs ns) {
  return static_cast<double>(ns) / 1e3;
}
constexpr double nsToS(DurationNs ns) {
  return static_cast<double>(ns) / 1e9;
}
// Rounds to the nearest nanosecond.
constexpr DurationNs msToNs(double ms) {
  return static_cast<DurationNs>(ms * 1e6 + (ms >= 0 ? 0.5 : -0.5));
}
constexpr DurationNs sToNs(double s) {
  return static_cast<DurationNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}
constexpr DurationNs usToNs(double us) {
  return static_cast<DurationNs>(us * 1e3 + (us >= 0 ? 0.5 : -0.5));
}

// Converts a POSIX timespec/timeval-style pair on CLOCK_MONOTONIC to a TimestampNs.
constexpr TimestampNs fromSecondsAndNs(std::int64_t seconds, std::int64_t nanoseconds) {
  return seconds * kNsPerS + nanoseconds;
}

}  // namespace periscope::core
