// bench/bench_robotlink.cpp — IRB140 IK/FK cost per solve; head pose predictor accuracy and cost.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "robotlink/irb140_kinematics.h"
#include "tracking/pose_predictor.h"
#include "tracking/synthetic_head_motion.h"

namespace {

using namespace periscope::robotlink;
using namespace periscope::tracking;

// 1024 random reachable poses (FK of random in-limit joints), cycled so the branch pattern
// varies as it does in use.
std::vector<Eigen::Isometry3d> randomPoses(std::vector<JointsRad>* joints = nullptr) {
  std::mt19937_64 rng(42);
  const JointLimits& lim = irb140Limits();
  std::vector<Eigen::Isometry3d> poses;
  for (int n = 0; n < 1024; ++n) {
    JointsRad q;
    for (std::size_t j = 0; j < 6; ++j)
      q[j] = std::uniform_real_distribution<double>(lim.min_rad[j], lim.max_rad[j])(rng);
    poses.push_back(irb140Forward(q));
    if (joints) joints->push_back(q);
  }
  return poses;
}

// All analytic branches of one pose.
void BM_Irb140InverseAllBranches(benchmark::State& state) {
  const auto poses = randomPoses();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(irb140Inverse(poses[i++ & 1023]));
  }
}
BENCHMARK(BM_Irb140InverseAllBranches);

// What the safety limiter calls per target: all branches, limits, ±2π variants, nearest.
void BM_Irb140NearestSolution(benchmark::State& state) {
  std::vector<JointsRad> joints;
  const auto poses = randomPoses(&joints);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 1023;
    benchmark::DoNotOptimize(irb140NearestSolution(poses[k], joints[k]));
  }
}
BENCHMARK(BM_Irb140NearestSolution);

void BM_Irb140Forward(benchmark::State& state) {
  std::vector<JointsRad> joints;
  randomPoses(&joints);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(irb140Forward(joints[i++ & 1023]));
}
BENCHMARK(BM_Irb140Forward);

void BM_Irb140Singularity(benchmark::State& state) {
  std::vector<JointsRad> joints;
  randomPoses(&joints);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(irb140Singularity(joints[i++ & 1023]));
}
BENCHMARK(BM_Irb140Singularity);

// The low-passed constant-velocity model's accuracy on the synthetic generator (the default
// Kalman model is judged on the independent corpus in bench_prediction): 500 Hz samples with 0.01° noise, 10 minutes,
// predicted `horizon` ahead and compared with the noise-free truth then. "fast" = the sample
// or its target time lies in a quick turn (up to 600 °/s); "natural" = neither does.
// Arguments: horizon_ms, use_acceleration (0/1), smoothing_ms.
void BM_PredictorAccuracy(benchmark::State& state) {
  using namespace periscope;
  const double horizon_ms = static_cast<double>(state.range(0));
  const bool accel = state.range(1) != 0;
  const double smoothing_ms = static_cast<double>(state.range(2));
  const SyntheticHeadMotion motion(
      {.seed = 11, .fast_segments = true, .peak_speed_deg_s = 600, .noise_deg = 0.01});
  double sq[2] = {0, 0}, worst[2] = {0, 0};
  long n[2] = {0, 0};
  for (auto _ : state) {
    PosePredictor pred({.horizon_ms = horizon_ms,
                        .use_acceleration = accel,
                        .smoothing_ms = smoothing_ms,
                        .model = tracking::PredictionModel::kConstantVelocity});
    const core::DurationNs h = core::msToNs(horizon_ms);
    for (core::DurationNs t = 0; t < core::sToNs(600); t += 2'000'000) {
      pred.addSample(motion.measured(t));
      if (t < core::sToNs(1)) continue;  // filter warm-up
      const double err = core::radToDeg(
          core::angularDistanceRad(pred.predict()->orientation, motion.truth(t + h).orientation));
      const int k = motion.inFastSegment(t) || motion.inFastSegment(t + h) ? 1 : 0;
      sq[k] += err * err;
      worst[k] = std::max(worst[k], err);
      ++n[k];
    }
  }
  state.counters["natural_rms_deg"] = std::sqrt(sq[0] / static_cast<double>(n[0]));
  state.counters["natural_max_deg"] = worst[0];
  state.counters["fast_rms_deg"] = std::sqrt(sq[1] / static_cast<double>(n[1]));
  state.counters["fast_max_deg"] = worst[1];
}
BENCHMARK(BM_PredictorAccuracy)
    ->ArgNames({"horizon_ms", "accel", "smoothing_ms"})
    ->Args({0, 0, 8})
    ->Args({20, 0, 8})
    ->Args({40, 0, 8})
    ->Args({95, 0, 8})
    ->Args({20, 1, 8})
    ->Args({40, 1, 8})
    ->Args({95, 1, 8})
    ->Args({40, 0, 2})
    ->Args({40, 0, 20})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Cost of one addSample + predict (the robot loop does this per head sample).
void BM_PredictorStep(benchmark::State& state) {
  using namespace periscope;
  const SyntheticHeadMotion motion({.seed = 11, .noise_deg = 0.01});
  std::vector<core::Pose> samples;
  for (int i = 0; i < 4096; ++i) samples.push_back(motion.measured(i * 2'000'000LL));
  PosePredictor pred({});
  std::size_t i = 0;
  core::DurationNs offset = 0;
  for (auto _ : state) {
    core::Pose p = samples[i & 4095];
    if ((++i & 4095) == 0) offset += 4096LL * 2'000'000;
    p.time_ns += offset;
    pred.addSample(p);
    benchmark::DoNotOptimize(pred.predict());
  }
}
BENCHMARK(BM_PredictorStep);

}  // namespace
