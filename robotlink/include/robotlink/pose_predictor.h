// robotlink/pose_predictor.h — extrapolates the head pose to hide the loop's delay.
//
// Two orientation models (`[prediction] model`, docs/prediction.md has the measurements):
//  - kalman (default): a Kalman filter on orientation with angular velocity and acceleration
//    states driven by white jerk; the prediction starts from the filtered orientation and damps
//    the acceleration term as the horizon grows (acceleration decays with time constant
//    `acceleration_decay_ms`), so turn ends do not overshoot. A gyro's angular velocity, when
//    the source gives one, is fused as a second measurement.
//  - constant_velocity: constant angular velocity (optionally acceleration) from a first-order
//    low-pass of sample differences with time constant `smoothing_ms`.
// Both apply rotations in the world frame: q(t+h) = exp(θ(h)) · q(t). Position: constant
// velocity, low-passed with `smoothing_ms`. Irregular sample spacing is handled. One thread;
// value type; no allocation.
#pragma once

#include <array>
#include <optional>

#include "core/pose.h"
#include "robotlink/robotlink_config.h"

namespace periscope::robotlink {

class PosePredictor {
 public:
  explicit PosePredictor(const PredictionConfig& config);

  // Samples must come in increasing time; a repeat or an older one is ignored (returns false).
  bool addSample(const core::Pose& sample);
  // The same with a measured world-frame angular velocity (a gyro), rad/s.
  bool addSample(const core::Pose& sample, const Eigen::Vector3d& gyro_rad_s);
  void reset();

  // The pose at `target_ns` extrapolated from the newest sample; nullopt before any sample.
  std::optional<core::Pose> predictAt(core::TimestampNs target_ns) const;
  // At the newest sample's time plus the configured horizon.
  std::optional<core::Pose> predict() const;

  const Eigen::Vector3d& angularVelocityRadS() const { return omega_rad_s_; }  // world frame
  core::DurationNs horizonNs() const { return horizon_ns_; }

 private:
  bool add(const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s);
  void kalmanStep(const core::Pose& sample, double dt_s, const Eigen::Vector3d* gyro_rad_s);
  Eigen::Vector3d kalmanRotation(double horizon_s) const;  // from the filtered orientation
  void updateNoiseEstimate(const core::Pose& sample);

  PredictionConfig config_;
  core::DurationNs horizon_ns_;
  bool kalman_;
  double tau_s_;
  std::optional<core::Pose> last_;
  int samples_ = 0;
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();  // filtered (kalman)
  Eigen::Vector3d omega_rad_s_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha_rad_s2_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_ = Eigen::Matrix3d::Zero();  // of (angle, ω, α), same per axis
  double innovation_ratio_ = 1.0;  // recent innovations over what the covariance expects
  double omega_power_ = 0.0, alpha_power_ = 0.0;  // recent mean |ω|², |α|²
  std::array<core::Pose, 4> history_{};           // the newest samples, for the noise estimate
  std::size_t history_count_ = 0;
  double noise_rad_, noise_var_sum_;  // sensor noise per axis (estimated unless configured)
  Eigen::Vector3d velocity_mm_s_ = Eigen::Vector3d::Zero();
};

}  // namespace periscope::robotlink
