// core/clock.cpp — steady_clock behind core::Clock.
#include "core/clock.h"

#include <chrono>
#include <thread>

namespace periscope::core {

TimestampNs Clock::nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void Clock::sleepUntilNs(TimestampNs deadline_ns) {
  std::this_thread::sleep_until(
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline_ns)));
}

}  // namespace periscope::core
