// tracking/src/pose_predictor.cpp — Kalman and filtered-velocity head pose extrapolation.
#include "tracking/pose_predictor.h"

#include <algorithm>
#include <cmath>

namespace periscope::tracking {
namespace {

Eigen::Vector3d logMap(const Eigen::Quaterniond& q) {
  return core::rotationVector(q);
}
Eigen::Quaterniond expMap(const Eigen::Vector3d& v) {
  return core::fromRotationVector(v);
}

// A gap this long means tracking was lost: the filter starts again from the new sample.
constexpr double kRestartGapS = 0.25;
// The sensor noise estimate averages over this long and never drops below the floor (a
// quantised or resampled log can look noise-free, which would make the filter trust it blindly).
constexpr double kNoiseWindowS = 1.0;
constexpr double kMinNoiseDeg = 0.001;
// A bit-identical pose within this long of the previous one is a stale frame, not news.
constexpr double kStaleHoldS = 0.1;
// A log's timestamps may be when a frame was written, not when the pose was sampled: two
// samples 1 ms apart can be a frame's worth of motion apart. The speed limit allows for that.
constexpr double kTimingSlackS = 0.010;
// Between these measured sample intervals the Kalman tracks go from the tuning for 500–1000 Hz
// sensors (innovation-adaptive jerk) to the one for ~60 Hz application logs, where a large
// innovation is mostly timestamp error and inter-frame jerk, not a change of motion: there the
// adaptation only chases noise (MMSys'18 traces, tuning users: innovation_gain 2 → 0 took the
// worst RMS ratio to naive from 1.13 to 1.04; docs/prediction.md).
constexpr double kFastSourceIntervalS = 0.004, kSlowSourceIntervalS = 0.012;
constexpr double kSlowSourceJerkScale = 1.0 / 3.0;

// What the acceleration adds over `h` when it fades with time constant tau:
// ∫₀ʰ∫₀ˢ α·e^(−u/τ) du ds = α·τ²·(h/τ − 1 + e^(−h/τ)); ½·α·h² for small h.
double fadedAccelerationFactor(double h_s, double tau_s) {
  if (tau_s <= 0.0) return 0.0;
  const double x = h_s / tau_s;
  if (std::abs(x) < 1e-4) return 0.5 * h_s * h_s;
  return tau_s * tau_s * (x - 1.0 + std::exp(-x));
}

}  // namespace

PosePredictor::PosePredictor(const PredictionConfig& config)
    : config_(config),
      horizon_ns_(core::msToNs(config.horizon_ms)),
      kalman_(config.model == PredictionModel::kKalman),
      tracks_(config.fast_jerk_density_deg2_s5 > 0.0 ? 2 : 1),
      blend_(false),
      shrink_(false),
      tau_s_(config.smoothing_ms / 1000.0),
      // Estimated noise starts at the middle of what trackers show (0.005–0.02°).
      noise_rad_(
          core::degToRad(config.measurement_noise_deg > 0.0 ? config.measurement_noise_deg : 0.01)),
      noise_var_sum_(noise_rad_ * noise_rad_) {
  model_used_ = {true, tracks_ > 1, config.blend_finite_difference, config.blend_smooth_velocity};
  for (std::size_t i = 0; i < scores_.size(); ++i) {
    scores_[i].horizon_ns = core::msToNs(config.blend_horizons_ms[i]);
    // A horizon's worth of samples at up to 2.5 kHz; a faster source is scored on every
    // few samples (see add), so the ring never overruns.
    scores_[i].pending.resize(static_cast<std::size_t>(config.blend_horizons_ms[i] * 2.5) + 2);
    scores_[i].min_spacing_ns =
        scores_[i].horizon_ns / static_cast<core::DurationNs>(scores_[i].pending.size() - 1);
  }
  blend_ =
      kalman_ && (model_used_[1] || model_used_[kFiniteDifference] || model_used_[kSmoothVelocity]);
  shrink_ = blend_ && model_used_[kFiniteDifference] && config.shrink_window_ms > 0.0;
  reset();
}

void PosePredictor::reset() {
  last_.reset();
  glitch_since_ns_.reset();
  samples_ = 0;
  track_ = {};
  const double deg2 = core::degToRad(1.0) * core::degToRad(1.0);
  track_[0].jerk_density_rad2_s5 = config_.jerk_density_deg2_s5 * deg2;
  track_[1].jerk_density_rad2_s5 = config_.fast_jerk_density_deg2_s5 * deg2;
  omega_rad_s_.setZero();
  alpha_rad_s2_.setZero();
  recent_count_ = 0;
  omega_fd_rad_s_.setZero();
  for (HorizonScore& score : scores_) {
    score.begin = score.end = 0;
    // Until the models have been scored, the smooth filter alone.
    score.error_sq.fill(0.0);
    score.weight.fill(0.0);
    score.weight[0] = 1.0;
  }
  velocity_mm_s_.setZero();
}

Eigen::Vector3d PosePredictor::angularVelocityRadS() const {
  if (!kalman_) return omega_rad_s_;
  const auto weight = weightsAt(core::nsToS(scores_[0].horizon_ns));
  Eigen::Vector3d w = weight[kFiniteDifference] * omega_fd_rad_s_ +
                      (weight[0] + weight[kSmoothVelocity]) * track_[0].omega_rad_s;
  for (std::size_t i = 1; i < tracks_; ++i) w += weight[i] * track_[i].omega_rad_s;
  return w;
}

bool PosePredictor::addSample(const core::Pose& sample) {
  return add(sample, nullptr);
}

bool PosePredictor::addSample(const core::Pose& sample, const Eigen::Vector3d& gyro_rad_s) {
  return add(sample, config_.use_gyro && gyro_rad_s.allFinite() ? &gyro_rad_s : nullptr);
}

bool PosePredictor::add(const core::Pose& in, const Eigen::Vector3d* gyro_rad_s) {
  if (last_ && in.time_ns <= last_->time_ns) return false;
  core::Pose sample = in;
  // q and -q are one orientation; a source may hand either (sign flips between samples are
  // common in application logs). Every difference below then takes the short way.
  if (last_ && sample.orientation.dot(last_->orientation) < 0.0)
    sample.orientation.coeffs() = -sample.orientation.coeffs();
  if (last_ && !admit(sample)) return false;
  const double dt = last_ ? core::nsToS(sample.time_ns - last_->time_ns) : 0.0;
  if (last_ && kalman_ && dt > kRestartGapS) {
    reset();
    return add(sample, gyro_rad_s);
  }
  addAccepted(sample, gyro_rad_s);
  return true;
}

bool PosePredictor::admit(const core::Pose& sample) {
  const double dt = core::nsToS(sample.time_ns - last_->time_ns);
  // A frame that repeats the pose bit for bit carries no new measurement (the tracker had none
  // and the application resent the old one); fed in, it reads as a stop and then a double step.
  // A pose that stays put longer than a tracker ever goes without news is taken as it is.
  if (config_.ignore_repeated_poses && dt < kStaleHoldS &&
      sample.orientation.coeffs() == last_->orientation.coeffs() &&
      sample.position_mm == last_->position_mm) {
    ++repeats_;
    return false;
  }
  if (config_.max_head_speed_deg_s <= 0.0) return true;
  const double step_rad = last_->orientation.angularDistance(sample.orientation);
  const double allowed_rad =
      core::degToRad(config_.max_head_speed_deg_s) * (dt + kTimingSlackS) + 6.0 * noise_rad_;
  if (step_rad <= allowed_rad) {
    // After glitches, a pose that is reachable only because time has passed (faster than half
    // the limit) is where the tracker re-localised, not motion: start again from it.
    if (glitch_since_ns_ && step_rad > 0.5 * allowed_rad) reset();
    glitch_since_ns_.reset();
    return true;
  }
  ++glitches_;
  if (!glitch_since_ns_) glitch_since_ns_ = sample.time_ns;
  if (core::nsToS(sample.time_ns - *glitch_since_ns_) * 1000.0 < config_.glitch_restart_ms)
    return false;
  // Still "impossible" after this long: the tracker re-localised; follow it from here.
  glitch_since_ns_.reset();
  reset();
  return true;
}

void PosePredictor::addAccepted(const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s) {
  const double dt = last_ ? core::nsToS(sample.time_ns - last_->time_ns) : 0.0;
  if (last_) {
    const Eigen::Vector3d v_raw = (sample.position_mm - last_->position_mm) / dt;
    // A first-order low-pass, exact for any dt; the first difference initialises it.
    const double a = samples_ == 1 || tau_s_ <= 0.0 ? 1.0 : 1.0 - std::exp(-dt / tau_s_);
    velocity_mm_s_ += a * (v_raw - velocity_mm_s_);
    if (kalman_) {
      // The source's sample interval, over ~20 samples; a gap counts as 3 intervals at most.
      interval_s_ = interval_s_ > 0.0
                        ? interval_s_ + 0.05 * (std::min(dt, 3.0 * interval_s_) - interval_s_)
                        : dt;
      updateNoiseEstimate(sample);
      for (std::size_t i = 0; i < tracks_; ++i) kalmanStep(track_[i], sample, dt, gyro_rad_s);
    } else {
      const Eigen::Vector3d omega_raw =
          logMap(sample.orientation * last_->orientation.conjugate()) / dt;
      const Eigen::Vector3d omega_prev = omega_rad_s_;
      omega_rad_s_ += a * (omega_raw - omega_rad_s_);
      if (samples_ >= 2) {
        const Eigen::Vector3d alpha_raw = (omega_rad_s_ - omega_prev) / dt;
        alpha_rad_s2_ += a * (alpha_raw - alpha_rad_s2_);
      }
    }
  } else if (kalman_) {
    history_count_ = 0;
    updateNoiseEstimate(sample);
    for (std::size_t i = 0; i < tracks_; ++i) startTrack(track_[i], sample, gyro_rad_s);
  }
  if (kalman_) updateFiniteDifference(sample);
  if (blend_)
    for (HorizonScore& score : scores_) scoreModels(score, sample);
  last_ = sample;
  ++samples_;
  if (blend_) storePredictions(sample);
}

void PosePredictor::storePredictions(const core::Pose& sample) {
  // What each model predicts now for the scoring horizons, scored when that time has come.
  for (HorizonScore& score : scores_) {
    if (score.end != score.begin &&
        sample.time_ns - score.last_target_ns + score.horizon_ns < score.min_spacing_ns)
      continue;
    if (score.end - score.begin == score.pending.size()) ++score.begin;  // oldest dropped
    PendingPrediction& p = score.pending[score.end++ % score.pending.size()];
    score.last_target_ns = sample.time_ns + score.horizon_ns;
    p.target_ns = sample.time_ns + score.horizon_ns;
    const double h = core::nsToS(score.horizon_ns);
    for (std::size_t m = 0; m < kModels; ++m)
      if (model_used_[m]) p.orientation[m] = modelOrientation(m, h);
    if (!shrink_) continue;
    // The blend as this horizon's own weights make it, before any shrinking: that is the
    // forecast whose combination with the finite difference is being fitted.
    p.from = sample.orientation.conjugate();
    p.naive_rad = omega_fd_rad_s_ * h;
    p.blend_minus_naive_rad =
        blendRotation(score.weight, p.orientation, p.from, p.naive_rad) - p.naive_rad;
  }
}

void PosePredictor::startTrack(KalmanTrack& k, const core::Pose& sample,
                               const Eigen::Vector3d* gyro_rad_s) {
  // Orientation known to the measurement noise; velocity and acceleration barely at all.
  k.orientation = sample.orientation;
  const double r = noise_rad_;
  k.covariance = Eigen::Vector3d(r * r + 1e-12, std::pow(core::degToRad(300.0), 2),
                                 std::pow(core::degToRad(5000.0), 2))
                     .asDiagonal();
  if (gyro_rad_s) {
    k.omega_rad_s = *gyro_rad_s;
    k.covariance(1, 1) = std::pow(core::degToRad(config_.gyro_noise_deg_s), 2) + 1e-12;
  }
}

void PosePredictor::updateFiniteDifference(const core::Pose& sample) {
  recent_[recent_count_ % recent_.size()] = sample;
  ++recent_count_;
  if (recent_count_ < 2) return;
  // The stored sample whose age is nearest the window, as NaivePredictor picks it.
  const core::DurationNs window_ns = core::msToNs(config_.finite_difference_ms);
  const core::Pose* best = &recent_[(recent_count_ - 2) % recent_.size()];
  const std::size_t depth = std::min(recent_count_, recent_.size());
  for (std::size_t k = 2; k <= depth; ++k) {
    const core::Pose& older = recent_[(recent_count_ - k) % recent_.size()];
    if (std::abs((sample.time_ns - older.time_ns) - window_ns) <
        std::abs((sample.time_ns - best->time_ns) - window_ns))
      best = &older;
    if (sample.time_ns - older.time_ns > window_ns) break;
  }
  omega_fd_rad_s_ = logMap(sample.orientation * best->orientation.conjugate()) /
                    core::nsToS(sample.time_ns - best->time_ns);
}

void PosePredictor::scoreModels(HorizonScore& score, const core::Pose& sample) {
  if (!last_) return;
  const double dt = core::nsToS(sample.time_ns - last_->time_ns);
  const double beta = 1.0 - std::exp(-dt / (config_.blend_window_ms / 1000.0));
  const double beta_shrink =
      shrink_ ? 1.0 - std::exp(-dt / (config_.shrink_window_ms / 1000.0)) : 0.0;
  bool scored = false;
  while (score.begin != score.end) {
    const PendingPrediction& p = score.pending[score.begin % score.pending.size()];
    if (p.target_ns > sample.time_ns) break;
    // The head at the target time, between the two samples around it.
    const double span = static_cast<double>(sample.time_ns - last_->time_ns);
    const double u = std::clamp(static_cast<double>(p.target_ns - last_->time_ns) / span, 0.0, 1.0);
    const Eigen::Quaterniond at = last_->orientation.slerp(u, sample.orientation);
    for (std::size_t m = 0; m < kModels; ++m) {
      if (!model_used_[m]) continue;
      const double e = at.angularDistance(p.orientation[m]);
      double& avg = score.error_sq[m];
      avg = avg > 0.0 ? avg + beta * (e * e - avg) : e * e;  // the first score sets it
    }
    if (shrink_) scoreBlend(score, p, at, beta_shrink);
    scored = true;
    ++score.begin;
  }
  if (!scored) return;
  if (shrink_ && score.shrink_dd > 0.0)
    score.shrink = std::clamp(score.shrink_rd / score.shrink_dd, 0.0, 1.0);
  // Weights ∝ (error² + floor)^-p; the floor (a sliver of the sensor noise) keeps them finite.
  const double floor = 1e-3 * noise_rad_ * noise_rad_;
  double total = 0.0;
  for (std::size_t m = 0; m < kModels; ++m) {
    const double x = score.error_sq[m] + floor;
    // x^-1.5, the default, without pow (this runs for every model at every sample).
    const double w = config_.blend_sharpness == 1.5 ? 1.0 / (x * std::sqrt(x))
                                                    : std::pow(x, -config_.blend_sharpness);
    score.weight[m] = model_used_[m] ? w : 0.0;
    total += score.weight[m];
  }
  for (double& w : score.weight) w /= total;
}

void PosePredictor::scoreBlend(HorizonScore& score, const PendingPrediction& p,
                               const Eigen::Quaterniond& at, double beta) const {
  // Bates and Granger's combination of two forecasts ("The Combination of Forecasts", Oper. Res.
  // Q. 20:451–468, 1969), as a regression through naive: truth − naive ≈ λ·(blend − naive),
  // λ = ⟨r·d⟩ / ⟨|d|²⟩ over the recent window. λ = 1 is the blend, 0 naive; where the blend is
  // the worse forecast (a slow, jittery source), λ falls and the prediction with it.
  const Eigen::Vector3d r = logMap(at * p.from) - p.naive_rad;
  const Eigen::Vector3d& d = p.blend_minus_naive_rad;
  score.shrink_rd += beta * (r.dot(d) - score.shrink_rd);
  score.shrink_dd += beta * (d.squaredNorm() - score.shrink_dd);
}

Eigen::Vector3d PosePredictor::blendRotation(
    const std::array<double, PosePredictor::kModels>& weight,
    const std::array<Eigen::Quaterniond, kModels>& orientation, const Eigen::Quaterniond& from,
    const Eigen::Vector3d& naive_rad) const {
  // The weighted mean of the models' rotations away from the newest sample.
  Eigen::Vector3d rot = Eigen::Vector3d::Zero();
  for (std::size_t m = 0; m < kModels; ++m) {
    if (weight[m] <= 0.0) continue;
    rot += weight[m] * (m == kFiniteDifference ? naive_rad : logMap(orientation[m] * from));
  }
  return rot;
}

std::array<double, PosePredictor::kModels> PosePredictor::weightsAt(double h) const {
  const HorizonScore& lo = scores_[0];
  const HorizonScore& hi = scores_[1];
  const double h_lo = core::nsToS(lo.horizon_ns), h_hi = core::nsToS(hi.horizon_ns);
  // In log horizon between the two scored ones, held beyond them.
  const double u = h <= h_lo || h_hi <= h_lo ? 0.0
                   : h >= h_hi               ? 1.0
                                             : std::log(h / h_lo) / std::log(h_hi / h_lo);
  std::array<double, kModels> w{};
  for (std::size_t m = 0; m < kModels; ++m) w[m] = lo.weight[m] + u * (hi.weight[m] - lo.weight[m]);
  if (!shrink_) return w;
  // Shrinking toward naive is mixing the weights toward the finite difference alone.
  const double lambda = lo.shrink + u * (hi.shrink - lo.shrink);
  for (double& x : w) x *= lambda;
  w[kFiniteDifference] += 1.0 - lambda;
  return w;
}

void PosePredictor::updateNoiseEstimate(const core::Pose& sample) {
  history_[history_count_ % history_.size()] = sample;
  ++history_count_;
  if (config_.measurement_noise_deg > 0.0 || history_count_ < history_.size()) return;
  // The third divided difference of four samples cancels any motion up to constant
  // acceleration (head jerk leaks in only at (jerk·dt³)², far below sensor noise), so what is
  // left is noise with a known gain: f = Σ c_k·θ_k, E[f²] = σ²·Σ c_k².
  const core::Pose& ref = history_[(history_count_ - 1) % history_.size()];
  double t[4];
  Eigen::Vector3d theta[4];
  for (std::size_t k = 0; k < 4; ++k) {
    const core::Pose& p = history_[(history_count_ - 4 + k) % history_.size()];
    t[k] = core::nsToS(p.time_ns - ref.time_ns);
    theta[k] = logMap(p.orientation * ref.orientation.conjugate());
  }
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  double gain_sq = 0.0;
  for (int k = 0; k < 4; ++k) {
    double c = 1.0;
    for (int j = 0; j < 4; ++j)
      if (j != k) c /= t[k] - t[j];
    f += c * theta[k];
    gain_sq += c * c;
  }
  const double var = f.squaredNorm() / (3.0 * gain_sq);
  const double dt = t[3] - t[2];
  const double beta = 1.0 - std::exp(-dt / kNoiseWindowS);
  // Clipped so that a burst of model error (the peak jerk of a very quick turn) moves it little.
  noise_var_sum_ += beta * (std::min(var, 9.0 * noise_var_sum_) - noise_var_sum_);
  noise_rad_ = std::max(std::sqrt(noise_var_sum_), core::degToRad(kMinNoiseDeg));
}

void PosePredictor::kalmanStep(KalmanTrack& k, const core::Pose& sample, double dt,
                               const Eigen::Vector3d* gyro_rad_s) const {
  // Time update: constant acceleration over dt, white jerk of density q in between.
  k.orientation =
      (expMap(k.omega_rad_s * dt + 0.5 * k.alpha_rad_s2 * dt * dt) * k.orientation).normalized();
  k.omega_rad_s += k.alpha_rad_s2 * dt;
  Eigen::Matrix3d F;
  F << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  // Adaptive: the model's jerk grows with speed (as a 1€ filter's cutoff does) and with how
  // far recent measurements disagreed with the model (the normalised innovation, averaged),
  // so a head at rest or drifting is smoothed hard and a fast or shaking one tracked tightly.
  const double speed_ratio =
      config_.jerk_speed_scale_deg_s > 0.0
          ? core::radToDeg(k.omega_rad_s.norm()) / config_.jerk_speed_scale_deg_s
          : 0.0;
  const double surprise = std::max(1.0, k.innovation_ratio);
  const double slow = std::clamp(
      (interval_s_ - kFastSourceIntervalS) / (kSlowSourceIntervalS - kFastSourceIntervalS), 0.0,
      1.0);
  const double innovation_gain = config_.innovation_gain * (1.0 - slow);
  const double q =
      k.jerk_density_rad2_s5 * (1.0 - slow * (1.0 - kSlowSourceJerkScale)) *
      (1.0 + speed_ratio * speed_ratio) *
      (innovation_gain == 2.0 ? surprise * surprise : std::pow(surprise, innovation_gain));
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  Eigen::Matrix3d Q;
  Q << dt3 * dt2 / 20.0, dt2 * dt2 / 8.0, dt3 / 6.0,  //
      dt2 * dt2 / 8.0, dt3 / 3.0, dt2 / 2.0,          //
      dt3 / 6.0, dt2 / 2.0, dt;
  k.covariance = F * k.covariance * F.transpose() + q * Q;

  // Orientation measurement: the innovation is the small rotation from the filtered
  // orientation to the measured one, in the world frame.
  const double r = noise_rad_;
  const Eigen::Vector3d innovation = logMap(sample.orientation * k.orientation.conjugate());
  const double innovation_var = k.covariance(0, 0) + r * r + 1e-15;
  const double nis = innovation.squaredNorm() / (3.0 * innovation_var);
  const double tau_nis_s = config_.innovation_window_ms / 1000.0;
  k.innovation_ratio +=
      (tau_nis_s > 0.0 ? 1.0 - std::exp(-dt / tau_nis_s) : 1.0) * (nis - k.innovation_ratio);
  Eigen::Vector3d gain = k.covariance.col(0) / innovation_var;
  k.orientation = (expMap(gain(0) * innovation) * k.orientation).normalized();
  k.omega_rad_s += gain(1) * innovation;
  k.alpha_rad_s2 += gain(2) * innovation;
  k.covariance -= gain * k.covariance.row(0);

  if (gyro_rad_s) {
    const double rg = core::degToRad(config_.gyro_noise_deg_s);
    const Eigen::Vector3d gyro_innovation = *gyro_rad_s - k.omega_rad_s;
    gain = k.covariance.col(1) / (k.covariance(1, 1) + rg * rg + 1e-15);
    k.orientation = (expMap(gain(0) * gyro_innovation) * k.orientation).normalized();
    k.omega_rad_s += gain(1) * gyro_innovation;
    k.alpha_rad_s2 += gain(2) * gyro_innovation;
    k.covariance -= gain * k.covariance.row(1);
  }
  k.covariance = 0.5 * (k.covariance + k.covariance.transpose());  // keep it symmetric

  const double tau_f_s = config_.frequency_window_ms / 1000.0;
  const double beta = tau_f_s > 0.0 ? 1.0 - std::exp(-dt / tau_f_s) : 1.0;
  k.omega_power += beta * (k.omega_rad_s.squaredNorm() - k.omega_power);
  k.alpha_power += beta * (k.alpha_rad_s2.squaredNorm() - k.alpha_power);
}

Eigen::Vector3d PosePredictor::trackRotation(const KalmanTrack& k, double h) const {
  if (h <= 0.0) return k.omega_rad_s * h + 0.5 * k.alpha_rad_s2 * h * h;
  if (!config_.harmonic) {
    return k.omega_rad_s * h +
           k.alpha_rad_s2 * fadedAccelerationFactor(h, config_.acceleration_decay_ms / 1000.0);
  }
  // Extrapolate as an oscillation at the motion's own recent frequency, ω0² = <|α|²>/<|ω|²>:
  // exact for a sinusoid of any phase, constant acceleration as ω0 → 0. Up to a quarter period
  // ahead; beyond that the head is predicted to stay at the swing's end (tremor, turn ends).
  const double w0 = std::sqrt(k.alpha_power / std::max(k.omega_power, 1e-18));
  if (w0 * h < 1e-4) return k.omega_rad_s * h + 0.5 * k.alpha_rad_s2 * h * h;
  const double x = std::min(w0 * h, 0.5 * core::kPi);
  return k.omega_rad_s * (std::sin(x) / w0) + k.alpha_rad_s2 * ((1.0 - std::cos(x)) / (w0 * w0));
}

Eigen::Quaterniond PosePredictor::modelOrientation(std::size_t model, double h) const {
  if (model == kFiniteDifference) return expMap(omega_fd_rad_s_ * h) * last_->orientation;
  if (model == kSmoothVelocity) return expMap(track_[0].omega_rad_s * h) * track_[0].orientation;
  const KalmanTrack& k = track_[model];
  return expMap(trackRotation(k, h)) * k.orientation;
}

std::optional<core::Pose> PosePredictor::predictAt(core::TimestampNs target_ns) const {
  if (!last_) return std::nullopt;
  const double h = core::nsToS(target_ns - last_->time_ns);
  core::Pose out = *last_;
  if (kalman_ && !blend_) {
    out.orientation = modelOrientation(0, h).normalized();
  } else if (kalman_) {
    const auto weight = weightsAt(h);
    std::array<Eigen::Quaterniond, kModels> orientation;
    for (std::size_t m = 0; m < kModels; ++m)
      if (weight[m] > 0.0 && m != kFiniteDifference) orientation[m] = modelOrientation(m, h);
    const Eigen::Vector3d rot = blendRotation(weight, orientation, last_->orientation.conjugate(),
                                              Eigen::Vector3d(omega_fd_rad_s_ * h));
    out.orientation = (expMap(rot) * last_->orientation).normalized();
  } else {
    Eigen::Vector3d rot = omega_rad_s_ * h;
    if (config_.use_acceleration) rot += 0.5 * alpha_rad_s2_ * h * h;
    out.orientation = (expMap(rot) * last_->orientation).normalized();
  }
  out.position_mm = last_->position_mm + velocity_mm_s_ * h;
  out.time_ns = target_ns;
  return out;
}

std::optional<core::Pose> PosePredictor::predict() const {
  if (!last_) return std::nullopt;
  return predictAt(last_->time_ns + horizon_ns_);
}

}  // namespace periscope::tracking
