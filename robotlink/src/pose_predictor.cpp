// robotlink/src/pose_predictor.cpp — filtered-velocity head pose extrapolation.
#include "robotlink/pose_predictor.h"

#include <cmath>

namespace periscope::robotlink {
namespace {

// Rotation vector of a unit quaternion (axis · angle, angle in [0, π]).
Eigen::Vector3d logMap(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.w() < 0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return q.vec() * (2.0 * std::atan2(s, q.w()) / s);
}

Eigen::Quaterniond expMap(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12)
    return Eigen::Quaterniond(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

}  // namespace

PosePredictor::PosePredictor(const PredictionConfig& config)
    : horizon_ns_(core::msToNs(config.horizon_ms)),
      use_acceleration_(config.use_acceleration),
      tau_s_(config.smoothing_ms / 1000.0) {}

void PosePredictor::reset() {
  last_.reset();
  samples_ = 0;
  omega_rad_s_.setZero();
  alpha_rad_s2_.setZero();
  velocity_mm_s_.setZero();
}

bool PosePredictor::addSample(const core::Pose& sample) {
  if (last_ && sample.time_ns <= last_->time_ns) return false;
  if (last_) {
    const double dt = core::nsToS(sample.time_ns - last_->time_ns);
    const Eigen::Vector3d omega_raw =
        logMap(sample.orientation * last_->orientation.conjugate()) / dt;
    const Eigen::Vector3d v_raw = (sample.position_mm - last_->position_mm) / dt;
    // A first-order low-pass, exact for any dt; the first difference initialises it.
    const double a = samples_ == 1 || tau_s_ <= 0.0 ? 1.0 : 1.0 - std::exp(-dt / tau_s_);
    const Eigen::Vector3d omega_prev = omega_rad_s_;
    omega_rad_s_ += a * (omega_raw - omega_rad_s_);
    velocity_mm_s_ += a * (v_raw - velocity_mm_s_);
    if (samples_ >= 2) {
      const Eigen::Vector3d alpha_raw = (omega_rad_s_ - omega_prev) / dt;
      alpha_rad_s2_ += a * (alpha_raw - alpha_rad_s2_);
    }
  }
  last_ = sample;
  ++samples_;
  return true;
}

std::optional<core::Pose> PosePredictor::predictAt(core::TimestampNs target_ns) const {
  if (!last_) return std::nullopt;
  const double h = core::nsToS(target_ns - last_->time_ns);
  Eigen::Vector3d rot = omega_rad_s_ * h;
  if (use_acceleration_) rot += 0.5 * alpha_rad_s2_ * h * h;
  core::Pose out = *last_;
  out.orientation = (expMap(rot) * last_->orientation).normalized();
  out.position_mm = last_->position_mm + velocity_mm_s_ * h;
  out.time_ns = target_ns;
  return out;
}

std::optional<core::Pose> PosePredictor::predict() const {
  if (!last_) return std::nullopt;
  return predictAt(last_->time_ns + horizon_ns_);
}

}  // namespace periscope::robotlink
