// bench/bench_prediction.cpp — head-pose prediction on the independent corpus: accuracy table
// (class × horizon × {naive, default}) and per-sample cost.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "tracking/head_motion_corpus.h"
#include "tracking/pose_predictor.h"
#include "tracking/prediction_eval.h"

namespace {

using namespace periscope;
using namespace periscope::tracking;

// Accuracy on one class at 0.01° noise, corpus seed 5 (the defaults were tuned on seeds 1–4).
// Arguments: class index, rate_hz, with_gyro (0/1). Counters: RMS and max per horizon, degrees.
void BM_PredictionAccuracy(benchmark::State& state) {
  const auto motion = kMotionClasses[static_cast<std::size_t>(state.range(0))];
  const double rate_hz = static_cast<double>(state.range(1));
  const bool gyro = state.range(2) != 0;
  const HeadMotionTrace trace({.motion = motion, .seed = 5, .rate_hz = rate_hz, .noise_deg = 0.01});
  std::vector<HorizonErrors> scores;
  for (auto _ : state) scores = evaluatePrediction(PredictionConfig{}, trace, {20, 40, 95}, gyro);
  state.SetLabel(std::string(motionClassName(motion)) + (gyro ? " +gyro" : ""));
  for (const auto& s : scores) {
    const std::string h = std::to_string(static_cast<int>(s.horizon_ms));
    state.counters["naive_rms_" + h] = s.naive.rms_deg;
    state.counters["naive_max_" + h] = s.naive.max_deg;
    state.counters["default_rms_" + h] = s.predictor.rms_deg;
    state.counters["default_max_" + h] = s.predictor.max_deg;
  }
  // The table, for people: one line per class and horizon.
  for (const auto& s : scores) {
    std::printf("| %-7s%s | %4.0f Hz | %3.0f ms | naive %7.3f / %7.3f | default %7.3f / %7.3f |\n",
                std::string(motionClassName(motion)).c_str(), gyro ? " +gyro" : "", rate_hz,
                s.horizon_ms, s.naive.rms_deg, s.naive.max_deg, s.predictor.rms_deg,
                s.predictor.max_deg);
  }
}
BENCHMARK(BM_PredictionAccuracy)
    ->ArgNames({"class", "rate_hz", "gyro"})
    ->ArgsProduct({{0, 1, 2, 3}, {500, 1000}, {0}})
    ->Args({1, 500, 1})
    ->Args({2, 500, 1})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Cost of one addSample + predict, per sample. Argument: 0 kalman (default), 1 constant
// velocity, 2 naive.
void BM_PredictionStep(benchmark::State& state) {
  const HeadMotionTrace trace({.motion = MotionClass::kTurns, .seed = 2, .duration_s = 8.192});
  std::vector<core::Pose> samples;
  for (const auto& s : trace.samples()) samples.push_back(s.measured);
  const std::size_t n = samples.size();
  PredictionConfig config;
  if (state.range(0) == 1) config.model = PredictionModel::kConstantVelocity;
  PosePredictor pred(config);
  NaivePredictor naive;
  std::size_t i = 0;
  core::DurationNs offset = 0;
  for (auto _ : state) {
    core::Pose p = samples[i];
    p.time_ns += offset;
    if (++i == n) {
      i = 0;
      offset += samples.back().time_ns + 2'000'000;
    }
    if (state.range(0) == 2) {
      naive.addSample(p);
      benchmark::DoNotOptimize(naive.predictAt(p.time_ns + 40'000'000));
    } else {
      pred.addSample(p);
      benchmark::DoNotOptimize(pred.predict());
    }
  }
  state.SetLabel(state.range(0) == 0   ? "kalman"
                 : state.range(0) == 1 ? "constant_velocity"
                                       : "naive");
}
BENCHMARK(BM_PredictionStep)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
