// tests/telemetry_signal_child.cpp — writes telemetry until SIGINT/SIGTERM, then exits cleanly.
// Usage: telemetry_signal_child <dir>. Prints "accepted <n>" on stdout at exit.
#include <cstdio>
#include <thread>

#include "core/clock.h"
#include "core/stop_signal.h"
#include "core/telemetry.h"

int main(int argc, char** argv) {
  using namespace periscope::core;
  if (argc != 2) return 2;
  installStopSignalHandlers();
  auto writer = TelemetryWriter::open(
      argv[1], {.queue_capacity_records = 1 << 16, .format = TelemetryFormat::kCsv});
  if (!writer) return 3;
  auto stream = (*writer)->addStream("frames", {"seq_index", "time_ns", "latency_ms"});
  if (!stream) return 4;
  // A second producer thread, as in the real process (render + robot threads).
  auto robot = (*writer)->addStream("robot", {"seq_index", "time_ns"});
  if (!robot) return 5;
  std::int64_t accepted = 0;
  std::thread other([&] {
    std::int64_t seq = 0;
    while (!stopRequested()) {
      if ((*robot)->push({seq, Clock::nowNs()})) ++seq;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  std::int64_t seq = 0;
  while (!stopRequested()) {
    // Only a record the writer accepted gets the next sequence number, so the file must hold
    // exactly 0..accepted-1.
    if ((*stream)->push({seq, Clock::nowNs(), 1.5 * static_cast<double>(seq)})) ++seq;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  other.join();
  accepted = seq;
  writer->reset();  // flush and close before reporting
  std::printf("accepted %lld\n", static_cast<long long>(accepted));
  return 0;
}
