// core/realtime_thread.h — real-time scheduling for the threads a stop must not wait behind.
//
// The safety threads (the EGM reply thread, the stop-input thread, the RAPID client) ask for
// SCHED_FIFO so that a busy machine (rendering, compiling, two busy loops) cannot delay a hold
// by whole scheduler slices. Without the right to use it (no CAP_SYS_NICE, rtprio limit 0) the
// thread runs at normal priority and the caller says so once.
#pragma once

#include <string>

namespace periscope::core {

// Puts the calling thread under SCHED_FIFO at `priority` (1..99). Returns "" on success, else
// the OS's reason. priority <= 0 asks for nothing and returns "".
std::string requestRealtimePriority(int priority);

}  // namespace periscope::core
