// bench/bench_analysis.cpp — cost of τ and Ψ on a 60 s trace at 250 Hz (the EGM rate).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "analysis/delay.h"
#include "analysis/src/interpolation.h"
#include "analysis/tracking_analysis.h"
#include "analysis/tracking_metrics.h"
#include "core/pose.h"

namespace {

using namespace periscope;

constexpr double kRateHz = 250.0;
constexpr double kDurationS = 60.0;
constexpr std::size_t kSamples = static_cast<std::size_t>(kRateHz * kDurationS);  // 15 000

double headLike(double t) {
  return 100 * std::sin(2 * core::kPi * 0.4 * t) + 40 * std::sin(2 * core::kPi * 1.3 * t + 1);
}

struct Signals {
  std::vector<double> t, a, b;
  Signals() {
    for (std::size_t i = 0; i < kSamples; ++i) {
      const double ti = static_cast<double>(i) / kRateHz;
      t.push_back(ti);
      a.push_back(headLike(ti));
      b.push_back(headLike(ti - 0.08));
    }
  }
};

std::vector<core::Pose> poses(double delay_s, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<core::Pose> out;
  for (double t = 0; t < kDurationS; t += (1.0 + jitter(rng)) / kRateHz) {
    const double u = t - delay_s;
    core::Pose p;
    p.time_ns = core::sToNs(t);
    p.position_mm = {headLike(u), headLike(u + 1.7), headLike(u + 3.1)};
    p.orientation = core::fromEulerZyx(
        core::EulerZyxDeg{0.1 * headLike(u + 0.5), 0.1 * headLike(u + 2), 0.2 * headLike(u + 4)});
    out.push_back(p);
  }
  return out;
}

// One axis: normalised cross-correlation over ±1 s of lag plus the parabolic peak.
void BM_DelayOneAxis(benchmark::State& state) {
  const Signals s;
  analysis::DelayOptions o;
  o.max_lag_s = static_cast<double>(state.range(0)) / 1000.0;
  for (auto _ : state)
    benchmark::DoNotOptimize(analysis::estimateDelay(s.a, s.b, 1.0 / kRateHz, o));
  state.counters["samples"] = static_cast<double>(kSamples);
}
BENCHMARK(BM_DelayOneAxis)->Arg(250)->Arg(1000)->Unit(benchmark::kMillisecond);

// One axis: trapezoidal area between curves.
void BM_PsiOneAxis(benchmark::State& state) {
  const Signals s;
  for (auto _ : state) benchmark::DoNotOptimize(analysis::areaBetweenCurves(s.t, s.a, s.b));
}
BENCHMARK(BM_PsiOneAxis)->Unit(benchmark::kMicrosecond);

// Interpolating one axis of an uneven log onto another's times.
void BM_InterpolateOneAxis(benchmark::State& state) {
  const Signals s;
  std::vector<double> q;
  for (std::size_t i = 0; i + 1 < kSamples; ++i) q.push_back((s.t[i] + s.t[i + 1]) / 2);
  for (auto _ : state) benchmark::DoNotOptimize(analysis::interpolateLinear(s.t, s.a, q));
}
BENCHMARK(BM_InterpolateOneAxis)->Unit(benchmark::kMicrosecond);

// The whole pair: Euler conversion, interpolation, offset fit, Ψ, and τ on all six axes.
void BM_TrackingPairSixAxes(benchmark::State& state) {
  const auto head = poses(0.0, 1), robot = poses(0.08, 2);
  for (auto _ : state) {
    auto r = analysis::analyzeTracking("bench", head, robot);
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_TrackingPairSixAxes)->Unit(benchmark::kMillisecond);

}  // namespace
