// tracking/eval/head_motion_corpus.cpp — the four motion classes and the naive predictor.
#include "tracking/head_motion_corpus.h"

#include <cmath>
#include <random>

namespace periscope::tracking {
namespace {

using core::degToRad;
using core::kPi;

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// Sines per axis: amplitude in [a_lo, a_hi]·scale, frequency log-uniform in [f_lo, f_hi] but
// capped so that no component peaks above `max_speed_deg_s`.
std::vector<HeadMotionTrace::Sine> makeSines(std::mt19937_64& rng, int count, double a_lo_deg,
                                             double a_hi_deg, double f_lo_hz, double f_hi_hz,
                                             double max_speed_deg_s) {
  std::vector<HeadMotionTrace::Sine> out;
  for (int k = 0; k < count; ++k) {
    const double a_deg = uniform(rng, a_lo_deg, a_hi_deg);
    const double f_cap = std::min(f_hi_hz, max_speed_deg_s / (2.0 * kPi * a_deg));
    const double f_hz =
        std::exp(uniform(rng, std::log(f_lo_hz), std::log(std::max(f_lo_hz, f_cap))));
    out.push_back({degToRad(a_deg), f_hz, uniform(rng, 0.0, 2.0 * kPi)});
  }
  return out;
}

double sumSines(const std::vector<HeadMotionTrace::Sine>& sines, double t_s) {
  double v = 0.0;
  for (const auto& s : sines)
    v += s.amplitude_rad * std::sin(2.0 * kPi * s.freq_hz * t_s + s.phase_rad);
  return v;
}

Eigen::Quaterniond fromYawPitchRoll(const Eigen::Vector3d& ypr_rad) {
  return core::fromEulerZyx(
      core::EulerZyxRad{.roll_rad = ypr_rad.z(), .pitch_rad = ypr_rad.y(), .yaw_rad = ypr_rad.x()});
}

Eigen::Vector3d logMap(const Eigen::Quaterniond& q) {
  return core::rotationVector(q);
}
Eigen::Quaterniond expMap(const Eigen::Vector3d& v) {
  return core::fromRotationVector(v);
}

}  // namespace

std::string_view motionClassName(MotionClass c) {
  switch (c) {
    case MotionClass::kNatural:
      return "natural";
    case MotionClass::kFast:
      return "fast";
    case MotionClass::kTurns:
      return "turns";
    case MotionClass::kTremor:
      return "tremor";
  }
  return "?";
}

HeadMotionTrace::HeadMotionTrace(const CorpusTraceOptions& options) : options_(options) {
  // The truth depends on (class, seed) only; the sampling noise also on the rate.
  std::mt19937_64 rng(options.seed * 7919 + static_cast<std::uint64_t>(options.motion) * 104729);
  const std::array<double, 3> axis_scale{1.0, 0.5, 0.3};  // yaw, pitch, roll
  switch (options.motion) {
    case MotionClass::kNatural:
      for (std::size_t a = 0; a < 3; ++a) {
        sines_[a] = makeSines(rng, a == 2 ? 2 : 3, 5.0 * axis_scale[a], 25.0 * axis_scale[a], 0.1,
                              1.5, 60.0 * axis_scale[a]);
      }
      break;
    case MotionClass::kFast: {
      for (std::size_t a = 0; a < 3; ++a)
        sines_[a] = makeSines(rng, 2, 1.0 * axis_scale[a], 5.0 * axis_scale[a], 0.1, 0.5, 20.0);
      // yaw = A(t)·sin φ(t): f(t) = f0 + Δf·cos(2π m t + ψ), A(t) = A0·(1 + δ·sin(2π n t + χ))
      // Every swing peaks at 300 °/s or more: the slowest one (lowest rate, smallest
      // amplitude) at `slowest_peak_deg_s`, the fastest about 1.6× that.
      const double f0 = uniform(rng, 1.8, 2.4);
      const double slowest_peak_deg_s = uniform(rng, 320.0, 400.0);
      const double df = uniform(rng, 0.1, 0.3);
      const double da = uniform(rng, 0.05, 0.12);
      fast_freq_hz_ = {f0, df, uniform(rng, 0.05, 0.2), uniform(rng, 0, 2 * kPi)};
      fast_amplitude_rad_ = {degToRad(slowest_peak_deg_s / (2.0 * kPi * (f0 - df) * (1.0 - da))),
                             da, uniform(rng, 0.05, 0.2), uniform(rng, 0, 2 * kPi)};
      fast_phase_rad_ = {uniform(rng, 0, 2 * kPi), uniform(rng, 0.05, 0.2),
                         uniform(rng, -1.0, 1.0)};
      break;
    }
    case MotionClass::kTurns: {
      for (std::size_t a = 0; a < 3; ++a)
        sines_[a] = makeSines(rng, 2, 0.5 * axis_scale[a], 2.0 * axis_scale[a], 0.2, 1.0, 10.0);
      Eigen::Vector3d at = Eigen::Vector3d::Zero();
      for (double t = uniform(rng, 0.3, 1.2); t < options.duration_s + 1.0;) {
        const double size_deg = uniform(rng, 30.0, 90.0);
        double sign = uniform(rng, 0, 1) < 0.5 ? -1.0 : 1.0;
        if (std::abs(core::radToDeg(at.x()) + sign * size_deg) > 90.0) sign = -sign;
        const double peak_deg_s = uniform(rng, 300.0, 600.0);
        const double duration_s = 1.875 * size_deg / peak_deg_s;  // minimum jerk: v_max = 1.875 D/T
        Eigen::Vector3d to = at;
        to.x() += degToRad(sign * size_deg);
        to.y() = std::clamp(to.y() + degToRad(size_deg * uniform(rng, -0.3, 0.3)), degToRad(-35.0),
                            degToRad(35.0));
        to.z() = degToRad(size_deg * uniform(rng, -0.05, 0.05));
        turns_.push_back({t, duration_s, at, to});
        at = to;
        t += duration_s + uniform(rng, 0.3, 1.2);
      }
      break;
    }
    case MotionClass::kTremor:
      for (std::size_t a = 0; a < 3; ++a) {
        sines_[a] = makeSines(rng, 2, 0.5 * axis_scale[a], 2.0 * axis_scale[a], 0.1, 0.5, 5.0);
        auto tremor = makeSines(rng, 3, 0.05 * axis_scale[a], 0.3 * axis_scale[a], 4.0, 12.0, 1e9);
        sines_[a].insert(sines_[a].end(), tremor.begin(), tremor.end());
      }
      break;
  }

  std::mt19937_64 noise_rng(rng() ^ static_cast<std::uint64_t>(options.rate_hz * 1000.0));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double period_s = 1.0 / options.rate_hz;
  const auto n = static_cast<std::size_t>(options.duration_s * options.rate_hz);
  samples_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Trackers sample on their own clock; ±10 % jitter keeps the predictors honest about dt.
    const double t_s = (static_cast<double>(i) + uniform(noise_rng, -0.1, 0.1)) * period_s;
    const auto t_ns = core::sToNs(t_s);
    CorpusSample s;
    s.measured = truth(t_ns);
    const Eigen::Vector3d noise(gauss(noise_rng), gauss(noise_rng), gauss(noise_rng));
    s.measured.orientation =
        (expMap(noise * degToRad(options.noise_deg)) * s.measured.orientation).normalized();
    const double eps_s = 1e-5;
    const Eigen::Quaterniond ahead = truth(t_ns + core::sToNs(eps_s)).orientation;
    const Eigen::Quaterniond behind = truth(t_ns - core::sToNs(eps_s)).orientation;
    const Eigen::Vector3d gyro_noise(gauss(noise_rng), gauss(noise_rng), gauss(noise_rng));
    s.gyro_rad_s = logMap(ahead * behind.conjugate()) / (2.0 * eps_s) +
                   gyro_noise * degToRad(options.gyro_noise_deg_s);
    samples_.push_back(s);
  }
}

Eigen::Vector3d HeadMotionTrace::anglesRad(double t_s) const {
  Eigen::Vector3d ypr(sumSines(sines_[0], t_s), sumSines(sines_[1], t_s), sumSines(sines_[2], t_s));
  if (options_.motion == MotionClass::kFast) {
    const auto& f = fast_freq_hz_;
    const auto& a = fast_amplitude_rad_;
    const auto& p = fast_phase_rad_;
    // φ = 2π∫f dt, in closed form for f = f0 + Δf·cos(2π m t + ψ)
    const double phase = 2.0 * kPi * f[0] * t_s +
                         f[1] / f[2] * (std::sin(2.0 * kPi * f[2] * t_s + f[3]) - std::sin(f[3])) +
                         p[0];
    const double amplitude = a[0] * (1.0 + a[1] * std::sin(2.0 * kPi * a[2] * t_s + a[3]));
    ypr.x() += amplitude * std::sin(phase);
    ypr.y() += p[1] * amplitude * std::sin(phase + p[2]);
  }
  if (options_.motion == MotionClass::kTurns) {
    Eigen::Vector3d base = Eigen::Vector3d::Zero();
    for (const auto& turn : turns_) {
      if (t_s < turn.start_s) break;
      const double u = std::min(1.0, (t_s - turn.start_s) / turn.duration_s);
      const double s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
      base = turn.from_rad + s * (turn.to_rad - turn.from_rad);
    }
    ypr += base;
  }
  return ypr;
}

core::Pose HeadMotionTrace::truth(core::TimestampNs t_ns) const {
  const double t_s = core::nsToS(t_ns);
  core::Pose p;
  p.time_ns = t_ns;
  p.orientation = fromYawPitchRoll(anglesRad(t_s));
  p.position_mm = Eigen::Vector3d(20.0 * std::sin(2.0 * kPi * 0.2 * t_s),
                                  10.0 * std::sin(2.0 * kPi * 0.13 * t_s + 1.0),
                                  15.0 * std::sin(2.0 * kPi * 0.17 * t_s + 2.0));
  return p;
}

void NaivePredictor::addSample(const core::Pose& sample) {
  ring_[count_ % ring_.size()] = sample;
  ++count_;
}

core::Pose NaivePredictor::predictAt(core::TimestampNs target_ns) const {
  const core::Pose& newest = ring_[(count_ - 1) % ring_.size()];
  if (count_ < 2) return newest;
  // The stored sample whose age is nearest the window.
  const core::Pose* best = &ring_[(count_ - 2) % ring_.size()];
  const std::size_t depth = std::min(count_, ring_.size());
  for (std::size_t k = 2; k <= depth; ++k) {
    const core::Pose& older = ring_[(count_ - k) % ring_.size()];
    if (std::abs((newest.time_ns - older.time_ns) - window_ns_) <
        std::abs((newest.time_ns - best->time_ns) - window_ns_))
      best = &older;
    if (newest.time_ns - older.time_ns > window_ns_) break;
  }
  const double dt = core::nsToS(newest.time_ns - best->time_ns);
  const Eigen::Vector3d omega = logMap(newest.orientation * best->orientation.conjugate()) / dt;
  const Eigen::Vector3d velocity = (newest.position_mm - best->position_mm) / dt;
  const double h = core::nsToS(target_ns - newest.time_ns);
  core::Pose out = newest;
  out.orientation = (expMap(omega * h) * newest.orientation).normalized();
  out.position_mm += velocity * h;
  out.time_ns = target_ns;
  return out;
}

}  // namespace periscope::tracking
