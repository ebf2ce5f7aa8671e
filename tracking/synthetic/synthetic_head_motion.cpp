// tracking/synthetic/synthetic_head_motion.cpp — the seeded head-motion generator.
#include "tracking/synthetic_head_motion.h"

#include <cmath>
#include <random>

namespace periscope::tracking {
namespace {

using core::degToRad;
constexpr double kTwoPi = 2.0 * core::kPi;

// splitmix64: a counter-based generator, so a sample depends only on (seed, key).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
double uniform01(std::uint64_t seed, std::uint64_t key) {
  return static_cast<double>(mix(seed ^ mix(key)) >> 11) * 0x1.0p-53;
}
double gaussian(std::uint64_t seed, std::uint64_t key) {
  const double u1 = std::max(uniform01(seed, key * 2 + 1), 1e-300);
  const double u2 = uniform01(seed, key * 2 + 2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

// Natural sinusoids: yaw ×3, pitch ×2, roll ×2, then x/y/z translation (7..9).
constexpr double kAmpDeg[7] = {25.0, 10.0, 5.0, 12.0, 5.0, 6.0, 3.0};
constexpr double kBaseHz[10] = {0.11, 0.23, 0.47, 0.13, 0.31, 0.09, 0.27, 0.07, 0.15, 0.10};
constexpr double kTransAmpMm[3] = {40.0, 15.0, 30.0};  // x (right), y (up), z (back)

// Integral of a raised-cosine speed profile, 0 → 1 over u in [0, 1].
double smoothStep(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u - std::sin(kTwoPi * u) / kTwoPi;
}

}  // namespace

SyntheticHeadMotion::SyntheticHeadMotion(const SyntheticMotionOptions& options)
    : options_(options) {
  for (int i = 0; i < 10; ++i) {
    phase_[i] = kTwoPi * uniform01(options_.seed, 1000 + static_cast<std::uint64_t>(i));
    freq_hz_[i] =
        kBaseHz[i] * (0.8 + 0.4 * uniform01(options_.seed, 2000 + static_cast<std::uint64_t>(i)));
  }
}

SyntheticHeadMotion::Turn SyntheticHeadMotion::turnInPeriod(std::int64_t period) const {
  // Periods come in pairs: turn away in the even one, back by the same angle in the odd one.
  const std::int64_t pair = period >= 0 ? period / 2 : (period - 1) / 2;
  const auto key = static_cast<std::uint64_t>(pair) * 16 + 0x100000;
  const double magnitude_deg = 30.0 + 60.0 * uniform01(options_.seed, key + 1);
  const double sign = uniform01(options_.seed, key + 2) < 0.5 ? -1.0 : 1.0;
  const double back = (period - 2 * pair) == 1 ? -1.0 : 1.0;
  const double peak = options_.peak_speed_deg_s * (0.5 + 0.5 * uniform01(options_.seed, key + 3));
  const auto pkey = static_cast<std::uint64_t>(period) * 16 + 0x200000;
  Turn turn;
  turn.yaw_deg = sign * back * magnitude_deg;
  turn.pitch_deg = turn.yaw_deg * (uniform01(options_.seed, key + 4) - 0.5) * 0.66;
  // Peak of a raised cosine is twice its mean speed: T = 2·angle / peak (the larger axis).
  const double angle = std::hypot(turn.yaw_deg, turn.pitch_deg);
  turn.duration_s = 2.0 * angle / peak;
  turn.start_s = static_cast<double>(period) * kFastPeriodS + 0.2 +
                 (kFastPeriodS - 0.4 - turn.duration_s) * uniform01(options_.seed, pkey + 5);
  return turn;
}

core::Pose SyntheticHeadMotion::truth(core::DurationNs t_ns) const {
  const double t = core::nsToS(t_ns);
  auto wave = [&](int i, double amp) {
    return amp * std::sin(kTwoPi * freq_hz_[i] * t + phase_[i]);
  };
  double yaw = wave(0, kAmpDeg[0]) + wave(1, kAmpDeg[1]) + wave(2, kAmpDeg[2]);
  double pitch = wave(3, kAmpDeg[3]) + wave(4, kAmpDeg[4]);
  const double roll = wave(5, kAmpDeg[5]) + wave(6, kAmpDeg[6]);
  if (options_.fast_segments) {
    const auto period = static_cast<std::int64_t>(std::floor(t / kFastPeriodS));
    // The odd period's turn undoes the even one's; before it completes, the even one holds.
    const std::int64_t even = period - (((period % 2) + 2) % 2);
    const Turn away = turnInPeriod(even);
    const Turn backward = turnInPeriod(even + 1);
    const double a = smoothStep((t - away.start_s) / away.duration_s);
    const double b = smoothStep((t - backward.start_s) / backward.duration_s);
    yaw += away.yaw_deg * a + backward.yaw_deg * b;
    pitch += away.pitch_deg * a + backward.pitch_deg * b;
  }
  core::Pose p;
  p.time_ns = t_ns;
  // HMD frame: yaw about y (up), pitch about x (right), roll about z (back).
  p.orientation = Eigen::AngleAxisd(degToRad(yaw), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(degToRad(pitch), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(degToRad(roll), Eigen::Vector3d::UnitZ());
  for (int k = 0; k < 3; ++k) {
    p.position_mm[k] = kTransAmpMm[k] * std::sin(kTwoPi * freq_hz_[7 + k] * t + phase_[7 + k]);
  }
  return p;
}

core::Pose SyntheticHeadMotion::measured(core::DurationNs t_ns) const {
  core::Pose p = truth(t_ns);
  if (options_.noise_deg <= 0.0) return p;
  const auto key = static_cast<std::uint64_t>(t_ns) * 4;
  const Eigen::Vector3d n(gaussian(options_.seed, key), gaussian(options_.seed, key + 1),
                          gaussian(options_.seed, key + 2));
  const Eigen::Vector3d rot = n * degToRad(options_.noise_deg);
  if (rot.norm() > 0.0) {
    p.orientation = (p.orientation * Eigen::AngleAxisd(rot.norm(), rot.normalized())).normalized();
  }
  return p;
}

bool SyntheticHeadMotion::inFastSegment(core::DurationNs t_ns) const {
  if (!options_.fast_segments) return false;
  const double t = core::nsToS(t_ns);
  const auto period = static_cast<std::int64_t>(std::floor(t / kFastPeriodS));
  const Turn turn = turnInPeriod(period);
  return t >= turn.start_s && t <= turn.start_s + turn.duration_s;
}

bool SyntheticHeadMotion::tracking(core::DurationNs t_ns) const {
  if (!options_.dropouts) return true;
  const double t = core::nsToS(t_ns);
  const auto period = static_cast<std::int64_t>(std::floor(t / kDropoutPeriodS));
  const auto key = static_cast<std::uint64_t>(period) * 16 + 0x300000;
  if (uniform01(options_.seed, key) > 0.6) return true;
  const double start = static_cast<double>(period) * kDropoutPeriodS +
                       (kDropoutPeriodS - 0.5) * uniform01(options_.seed, key + 1);
  const double length = 0.05 + 0.35 * uniform01(options_.seed, key + 2);
  return !(t >= start && t < start + length);
}

}  // namespace periscope::tracking
