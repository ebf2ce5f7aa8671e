// core/stop_signal.cpp — async-signal-safe SIGINT/SIGTERM flag.
#include "core/stop_signal.h"

#include <atomic>
#include <csignal>

namespace periscope::core {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void onStopSignal(int signo) {
  if (g_stop.exchange(true)) {
    std::signal(signo, SIG_DFL);
    std::raise(signo);
    return;
  }
  g_signal.store(signo);
}

}  // namespace

void installStopSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stopRequested() {
  return g_stop.load(std::memory_order_relaxed);
}
void requestStop() {
  g_stop.store(true);
}
void clearStopRequest() {
  g_stop.store(false);
  g_signal.store(0);
}
int stopSignalNumber() {
  return g_signal.load();
}

}  // namespace periscope::core
