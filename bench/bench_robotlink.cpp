// bench/bench_robotlink.cpp — IRB140 IK/FK cost per solve.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "robotlink/irb140_kinematics.h"

namespace {

using namespace periscope::robotlink;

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

}  // namespace
