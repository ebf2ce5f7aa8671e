// robotlink/src/pose_predictor.cpp — Kalman and filtered-velocity head pose extrapolation.
#include "robotlink/pose_predictor.h"

#include <cmath>

namespace periscope::robotlink {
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
      kalman_(config.model != "constant_velocity"),
      tau_s_(config.smoothing_ms / 1000.0),
      // Estimated noise starts at the middle of what trackers show (0.005–0.02°).
      noise_rad_(
          core::degToRad(config.measurement_noise_deg > 0.0 ? config.measurement_noise_deg : 0.01)),
      noise_var_sum_(noise_rad_ * noise_rad_) {}

void PosePredictor::reset() {
  last_.reset();
  samples_ = 0;
  orientation_ = Eigen::Quaterniond::Identity();
  omega_rad_s_.setZero();
  alpha_rad_s2_.setZero();
  covariance_.setZero();
  innovation_ratio_ = 1.0;
  omega_power_ = 0.0;
  alpha_power_ = 0.0;
  velocity_mm_s_.setZero();
}

bool PosePredictor::addSample(const core::Pose& sample) {
  return add(sample, nullptr);
}

bool PosePredictor::addSample(const core::Pose& sample, const Eigen::Vector3d& gyro_rad_s) {
  return add(sample, config_.use_gyro && gyro_rad_s.allFinite() ? &gyro_rad_s : nullptr);
}

bool PosePredictor::add(const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s) {
  if (last_ && sample.time_ns <= last_->time_ns) return false;
  const double dt = last_ ? core::nsToS(sample.time_ns - last_->time_ns) : 0.0;
  if (last_ && kalman_ && dt > kRestartGapS) {
    reset();
    return add(sample, gyro_rad_s);
  }
  if (last_) {
    const Eigen::Vector3d v_raw = (sample.position_mm - last_->position_mm) / dt;
    // A first-order low-pass, exact for any dt; the first difference initialises it.
    const double a = samples_ == 1 || tau_s_ <= 0.0 ? 1.0 : 1.0 - std::exp(-dt / tau_s_);
    velocity_mm_s_ += a * (v_raw - velocity_mm_s_);
    if (kalman_) {
      kalmanStep(sample, dt, gyro_rad_s);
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
    // Orientation known to the measurement noise; velocity and acceleration barely at all.
    orientation_ = sample.orientation;
    history_count_ = 0;
    updateNoiseEstimate(sample);
    const double r = noise_rad_;
    covariance_ = Eigen::Vector3d(r * r + 1e-12, std::pow(core::degToRad(300.0), 2),
                                  std::pow(core::degToRad(5000.0), 2))
                      .asDiagonal();
    if (gyro_rad_s) {
      omega_rad_s_ = *gyro_rad_s;
      covariance_(1, 1) = std::pow(core::degToRad(config_.gyro_noise_deg_s), 2) + 1e-12;
    }
  }
  last_ = sample;
  ++samples_;
  return true;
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

void PosePredictor::kalmanStep(const core::Pose& sample, double dt,
                               const Eigen::Vector3d* gyro_rad_s) {
  // Time update: constant acceleration over dt, white jerk of density q in between. The three
  // axes share one covariance because the noise is the same on each.
  orientation_ =
      (expMap(omega_rad_s_ * dt + 0.5 * alpha_rad_s2_ * dt * dt) * orientation_).normalized();
  omega_rad_s_ += alpha_rad_s2_ * dt;
  Eigen::Matrix3d F;
  F << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  // Adaptive: the model's jerk grows with speed (as a 1€ filter's cutoff does) and with how
  // far recent measurements disagreed with the model (the normalised innovation, averaged),
  // so a head at rest or drifting is smoothed hard and a fast or shaking one tracked tightly.
  const double speed_ratio =
      config_.jerk_speed_scale_deg_s > 0.0
          ? core::radToDeg(omega_rad_s_.norm()) / config_.jerk_speed_scale_deg_s
          : 0.0;
  const double surprise = std::max(1.0, innovation_ratio_);
  const double q = config_.jerk_density_deg2_s5 * (1.0 + speed_ratio * speed_ratio) *
                   std::pow(surprise, config_.innovation_gain) * core::degToRad(1.0) *
                   core::degToRad(1.0);
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  Eigen::Matrix3d Q;
  Q << dt3 * dt2 / 20.0, dt2 * dt2 / 8.0, dt3 / 6.0,  //
      dt2 * dt2 / 8.0, dt3 / 3.0, dt2 / 2.0,          //
      dt3 / 6.0, dt2 / 2.0, dt;
  covariance_ = F * covariance_ * F.transpose() + q * Q;

  // Orientation measurement: the innovation is the small rotation from the filtered
  // orientation to the measured one, in the world frame.
  updateNoiseEstimate(sample);
  const double r = noise_rad_;
  const Eigen::Vector3d innovation = logMap(sample.orientation * orientation_.conjugate());
  const double innovation_var = covariance_(0, 0) + r * r + 1e-15;
  const double nis = innovation.squaredNorm() / (3.0 * innovation_var);
  const double tau_nis_s = config_.innovation_window_ms / 1000.0;
  innovation_ratio_ +=
      (tau_nis_s > 0.0 ? 1.0 - std::exp(-dt / tau_nis_s) : 1.0) * (nis - innovation_ratio_);
  Eigen::Vector3d gain = covariance_.col(0) / innovation_var;
  orientation_ = (expMap(gain(0) * innovation) * orientation_).normalized();
  omega_rad_s_ += gain(1) * innovation;
  alpha_rad_s2_ += gain(2) * innovation;
  covariance_ -= gain * covariance_.row(0);

  if (gyro_rad_s) {
    const double rg = core::degToRad(config_.gyro_noise_deg_s);
    const Eigen::Vector3d gyro_innovation = *gyro_rad_s - omega_rad_s_;
    gain = covariance_.col(1) / (covariance_(1, 1) + rg * rg + 1e-15);
    orientation_ = (expMap(gain(0) * gyro_innovation) * orientation_).normalized();
    omega_rad_s_ += gain(1) * gyro_innovation;
    alpha_rad_s2_ += gain(2) * gyro_innovation;
    covariance_ -= gain * covariance_.row(1);
  }
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());  // keep it symmetric

  const double tau_f_s = config_.frequency_window_ms / 1000.0;
  const double beta = tau_f_s > 0.0 ? 1.0 - std::exp(-dt / tau_f_s) : 1.0;
  omega_power_ += beta * (omega_rad_s_.squaredNorm() - omega_power_);
  alpha_power_ += beta * (alpha_rad_s2_.squaredNorm() - alpha_power_);
}

Eigen::Vector3d PosePredictor::kalmanRotation(double h) const {
  if (h <= 0.0) return omega_rad_s_ * h + 0.5 * alpha_rad_s2_ * h * h;
  if (!config_.harmonic) {
    return omega_rad_s_ * h +
           alpha_rad_s2_ * fadedAccelerationFactor(h, config_.acceleration_decay_ms / 1000.0);
  }
  // Extrapolate as an oscillation at the motion's own recent frequency, ω0² = <|α|²>/<|ω|²>:
  // exact for a sinusoid of any phase, constant acceleration as ω0 → 0. Up to a quarter period
  // ahead; beyond that the head is predicted to stay at the swing's end (tremor, turn ends).
  const double w0 = std::sqrt(alpha_power_ / std::max(omega_power_, 1e-18));
  if (w0 * h < 1e-4) return omega_rad_s_ * h + 0.5 * alpha_rad_s2_ * h * h;
  const double x = std::min(w0 * h, 0.5 * core::kPi);
  return omega_rad_s_ * (std::sin(x) / w0) + alpha_rad_s2_ * ((1.0 - std::cos(x)) / (w0 * w0));
}

std::optional<core::Pose> PosePredictor::predictAt(core::TimestampNs target_ns) const {
  if (!last_) return std::nullopt;
  const double h = core::nsToS(target_ns - last_->time_ns);
  core::Pose out = *last_;
  if (kalman_) {
    out.orientation = (expMap(kalmanRotation(h)) * orientation_).normalized();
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

}  // namespace periscope::robotlink
