// bench/bench_telemetry_sink.cpp — the telemetry writer thread's cost per row, MCAP against the
// deprecated CSV, on the default run's mix of streams (head_pose and robot_target at 500 Hz,
// robot_state at 275 Hz, commands at 240 Hz, frames, capture): the sinks alone, no queues, so
// the figure is the writer thread's own CPU. Multiply by rows per second (about 1620 in a default
// run) for its share of a core; docs/telemetry.md has the figures.
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/src/csv_sink.h"
#include "core/src/mcap/mcap_sink.h"
#include "test_support.h"

namespace periscope::core {
namespace {

const std::vector<std::string> kHead{"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"};
const std::vector<std::string> kState{"time_ns", "x_mm",   "y_mm",   "z_mm",   "qw",
                                      "qx",      "qy",     "qz",     "j1_deg", "j2_deg",
                                      "j3_deg",  "j4_deg", "j5_deg", "j6_deg"};
const std::vector<std::string> kCommands{"seq_index", "send_ns", "reply_ns", "round_trip_ms",
                                         "robot_state_code"};

TelemetryRow row(std::initializer_list<TelemetryValue> v) {
  TelemetryRow r;
  r.count = static_cast<std::uint8_t>(v.size());
  std::copy(v.begin(), v.end(), r.values.begin());
  return r;
}

// One "millisecond" of a default run: rows in the proportions the run writes them.
void writeMix(TelemetrySink& sink, std::int64_t i) {
  const std::int64_t t = 2'413'556'140'051 + i * 2'000'000;
  const double s = std::sin(static_cast<double>(i) * 0.01);
  sink.write(0, row({t, -27.58 + s, -5.93 * s, 3.83, 0.967, -0.0091 * s, 0.2484, -0.055}));
  sink.write(1, row({t + 500, 469.97 + s, 3.7 * s, 825.25, 0.5417, 0.4545, -0.4545 * s, -0.5417,
                     0.0, 0.0, 0.0, 0.0, -80.0 + s, -180.0}));
  sink.write(2, row({i, t, t + 30'000, 0.03 + 0.001 * s, 1}));
}

template <class Make>
void runSink(benchmark::State& state, Make make) {
  const auto dir = test::freshTempDir("bench_sink");
  auto sink = make(dir);
  (void)sink->addStream(0, "head_pose", kHead);
  (void)sink->addStream(1, "robot_state", kState);
  (void)sink->addStream(2, "commands", kCommands);
  std::int64_t i = 0;
  for (auto _ : state) {
    writeMix(*sink, i++);
    // The writer thread's periodic call; the MCAP sink closes a chunk about once a second.
    if (i % 500 == 0) sink->afterDrain(Clock::nowNs());
  }
  sink->close({});
  state.SetItemsProcessed(state.iterations() * 3);  // rows
  state.counters["bytes_per_row"] =
      static_cast<double>(sink->bytesWritten()) / static_cast<double>(state.iterations() * 3);
}

void BM_TelemetrySinkCsv(benchmark::State& state) {
  runSink(state, [](const std::filesystem::path& d) { return makeCsvSink(d); });
}
void BM_TelemetrySinkMcap(benchmark::State& state) {
  runSink(state, [](const std::filesystem::path& d) {
    auto sink = mcap::makeMcapSink(d);
    return std::move(sink).value();
  });
}
BENCHMARK(BM_TelemetrySinkCsv)->Iterations(200000);  // 600k rows: about six minutes of a run
BENCHMARK(BM_TelemetrySinkMcap)->Iterations(200000);

}  // namespace
}  // namespace periscope::core
