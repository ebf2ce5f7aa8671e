// core/src/realtime_thread.cpp — SCHED_FIFO for the calling thread.
#include "core/realtime_thread.h"

#include <pthread.h>
#include <sched.h>

#include <cstring>

namespace periscope::core {

std::string requestRealtimePriority(int priority) {
  if (priority <= 0) return {};
  sched_param sp{};
  sp.sched_priority = priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  return err == 0 ? std::string() : std::string(std::strerror(err));
}

}  // namespace periscope::core
