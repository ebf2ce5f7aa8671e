// robotlink/pose_predictor.h — extrapolates the head pose to hide the loop's delay.
//
// Orientation: constant angular velocity (optionally constant angular acceleration) from a
// low-pass filtered estimate, applied in the world frame: q(t+h) = exp(ω·h + ½·α·h²) · q(t).
// Position: constant velocity, filtered the same way. The filter is a first-order low-pass with
// time constant `smoothing_ms`, so irregular sample spacing is handled. One thread; value type;
// no allocation.
#pragma once

#include <optional>

#include "core/pose.h"
#include "robotlink/robotlink_config.h"

namespace periscope::robotlink {

class PosePredictor {
 public:
  explicit PosePredictor(const PredictionConfig& config);

  // Samples must come in increasing time; a repeat or an older one is ignored (returns false).
  bool addSample(const core::Pose& sample);
  void reset();

  // The pose at `target_ns` extrapolated from the newest sample; nullopt before any sample.
  std::optional<core::Pose> predictAt(core::TimestampNs target_ns) const;
  // At the newest sample's time plus the configured horizon.
  std::optional<core::Pose> predict() const;

  const Eigen::Vector3d& angularVelocityRadS() const { return omega_rad_s_; }  // world frame
  core::DurationNs horizonNs() const { return horizon_ns_; }

 private:
  core::DurationNs horizon_ns_;
  bool use_acceleration_;
  double tau_s_;
  std::optional<core::Pose> last_;
  int samples_ = 0;
  Eigen::Vector3d omega_rad_s_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha_rad_s2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mm_s_ = Eigen::Vector3d::Zero();
};

}  // namespace periscope::robotlink
