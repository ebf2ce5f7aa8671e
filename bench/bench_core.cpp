// bench/bench_core.cpp — cost of the hot-path telemetry push and the clock read.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core/clock.h"
#include "core/telemetry.h"

namespace {

using namespace periscope::core;

void BM_ClockNow(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(Clock::nowNs());
}
BENCHMARK(BM_ClockNow);

// One 8-column record pushed while the writer thread drains to a real file.
void BM_TelemetryPush(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "periscope_bench_telemetry";
  auto writer = TelemetryWriter::open(dir, {.queue_capacity_records = 1 << 16});
  if (!writer) {
    state.SkipWithError(writer.error().message.c_str());
    return;
  }
  auto stream = (*writer)->addStream(
      "frames", {"a_ns", "b_ns", "c_ns", "d_ns", "e_ms", "f_ms", "g_ms", "h_count"});
  std::int64_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize((*stream)->push({i, i + 1, i + 2, i + 3, 0.5, 1.5, 2.5, i}));
    ++i;
  }
  state.counters["dropped"] = static_cast<double>((*stream)->dropped());
}
BENCHMARK(BM_TelemetryPush);

}  // namespace
