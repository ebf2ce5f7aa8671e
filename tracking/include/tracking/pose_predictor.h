// tracking/pose_predictor.h — extrapolates the head pose to hide the loop's delay.
//
// Two orientation models (`[prediction] model`, docs/prediction.md has the measurements):
//  - kalman (default): a blend of three predictions, each weighted by how well it predicted
//    the samples that have since arrived (mean squared error over `blend_window_ms`, scored at
//    a short and a long horizon, interpolated in between):
//      * a smooth Kalman filter on orientation with angular velocity and acceleration states
//        driven by white jerk (innovation-adaptive), extrapolated as an oscillation at the
//        motion's recent frequency;
//      * the same filter with a much larger jerk density, which tracks tremor and turn onsets;
//      * constant velocity from a plain 10 ms finite difference (the naive baseline);
//    and then the blend scores itself against that finite difference over `shrink_window_ms`
//    and moves toward it by the least-squares weight of the two (Bates & Granger 1969).
//    A gyro's angular velocity, when the source gives one, is fused into both filters.
//  - constant_velocity: constant angular velocity (optionally acceleration) from a first-order
//    low-pass of sample differences with time constant `smoothing_ms`.
// Both apply rotations in the world frame: q(t+h) = exp(θ(h)) · q(t). Position: constant
// velocity, low-passed with `smoothing_ms`. One thread; value type; allocates only when
// constructed.
// Real pose streams (docs/prediction.md, "What real streams look like") are taken as they come:
// irregular spacing and gaps are measured, not assumed; q and -q are one orientation (each
// sample is put in the previous one's hemisphere); with `ignore_repeated_poses`, a sample that
// repeats the previous pose exactly (a stale frame) is not news; a step faster than
// `max_head_speed_deg_s` no head makes is a tracking glitch, dropped and counted (a pose that
// stays there is taken after `glitch_restart_ms`: the tracker re-localised).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "core/pose.h"
#include "tracking/tracking_config.h"

namespace periscope::tracking {

class PosePredictor {
 public:
  explicit PosePredictor(const PredictionConfig& config);

  // Samples must come in increasing time; a repeated time or an older one, a stale repeat of
  // the previous pose and a glitch are ignored (returns false).
  bool addSample(const core::Pose& sample);
  // The same with a measured world-frame angular velocity (a gyro), rad/s.
  bool addSample(const core::Pose& sample, const Eigen::Vector3d& gyro_rad_s);
  void reset();

  // The pose at `target_ns` extrapolated from the newest sample; nullopt before any sample.
  std::optional<core::Pose> predictAt(core::TimestampNs target_ns) const;
  // At the newest sample's time plus the configured horizon.
  std::optional<core::Pose> predict() const;

  Eigen::Vector3d angularVelocityRadS() const;  // world frame
  core::DurationNs horizonNs() const { return horizon_ns_; }
  // Since construction (reset() keeps them): samples dropped as physically impossible steps,
  // and samples ignored as stale repeats of the previous pose.
  std::size_t glitchCount() const { return glitches_; }
  std::size_t repeatCount() const { return repeats_; }

 private:
  // One Kalman filter on (orientation, ω, α) per axis; the three axes share one covariance
  // because the noise is the same on each.
  struct KalmanTrack {
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // filtered
    Eigen::Vector3d omega_rad_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d alpha_rad_s2 = Eigen::Vector3d::Zero();
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    double jerk_density_rad2_s5 = 0.0;
    double innovation_ratio = 1.0;  // recent innovations over what the covariance expects
    double omega_power = 0.0, alpha_power = 0.0;  // recent mean |ω|², |α|²
  };
  // The models the prediction blends: the Kalman tracks (harmonic extrapolation), the plain
  // finite difference, and the smooth track at constant velocity.
  static constexpr std::size_t kTracks = 2;
  static constexpr std::size_t kFiniteDifference = kTracks;
  static constexpr std::size_t kSmoothVelocity = kTracks + 1;
  static constexpr std::size_t kModels = kTracks + 2;
  // A prediction each model made one scoring horizon ago, waiting for the sample that scores it.
  struct PendingPrediction {
    core::TimestampNs target_ns = 0;
    std::array<Eigen::Quaterniond, kModels> orientation;
    // For the blend's own score, rotation vectors away from the sample it was made at (`from`
    // is that sample's inverse): the finite difference's, and the blend's minus that.
    Eigen::Quaterniond from = Eigen::Quaterniond::Identity();
    Eigen::Vector3d naive_rad = Eigen::Vector3d::Zero(), blend_minus_naive_rad;
  };
  // Each model's recent mean squared error at one horizon, and the weights that follow.
  struct HorizonScore {
    core::DurationNs horizon_ns = 0;
    std::vector<PendingPrediction> pending;  // a ring; sized once, never grown
    std::size_t begin = 0, end = 0;
    core::DurationNs min_spacing_ns = 0;   // between the targets of two stored predictions
    core::TimestampNs last_target_ns = 0;  // of the newest one
    std::array<double, kModels> error_sq{};
    std::array<double, kModels> weight{};
    // The blend scored against the finite difference: with d = blend − naive and r = truth −
    // naive, the recent means of r·d and |d|² (kept over restarts: they describe the source);
    // their ratio, in [0, 1], is how far the prediction goes from naive toward the blend.
    double shrink_rd = 0.0, shrink_dd = 0.0, shrink = 1.0;
  };

  bool add(const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s);
  // Whether to take `sample` (already in the newest one's hemisphere): false for a stale
  // repeat or a glitch (counted); a glitch that persists restarts the filters.
  bool admit(const core::Pose& sample);
  void addAccepted(const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s);
  void storePredictions(const core::Pose& sample);
  void startTrack(KalmanTrack& k, const core::Pose& sample, const Eigen::Vector3d* gyro_rad_s);
  void kalmanStep(KalmanTrack& k, const core::Pose& sample, double dt_s,
                  const Eigen::Vector3d* gyro_rad_s) const;
  Eigen::Vector3d trackRotation(const KalmanTrack& k, double horizon_s) const;
  Eigen::Quaterniond modelOrientation(std::size_t model, double horizon_s) const;
  void updateNoiseEstimate(const core::Pose& sample);
  void updateFiniteDifference(const core::Pose& sample);
  void scoreModels(HorizonScore& score, const core::Pose& sample);
  void scoreBlend(HorizonScore& score, const PendingPrediction& p, const Eigen::Quaterniond& at,
                  double beta) const;
  Eigen::Vector3d blendRotation(const std::array<double, kModels>& weight,
                                const std::array<Eigen::Quaterniond, kModels>& orientation,
                                const Eigen::Quaterniond& from,
                                const Eigen::Vector3d& naive_rad) const;
  std::array<double, kModels> weightsAt(double horizon_s) const;

  PredictionConfig config_;
  core::DurationNs horizon_ns_;
  bool kalman_;
  std::size_t tracks_;  // Kalman tracks in use (1 without a fast track)
  bool blend_;          // more than one model, weighted by recent error
  bool shrink_;         // the blend scores itself against the finite difference
  std::array<bool, kModels> model_used_{};
  double tau_s_;
  std::optional<core::Pose> last_;
  int samples_ = 0;
  std::array<KalmanTrack, kTracks> track_{};
  Eigen::Vector3d omega_rad_s_ = Eigen::Vector3d::Zero();  // constant_velocity
  Eigen::Vector3d alpha_rad_s2_ = Eigen::Vector3d::Zero();
  // The finite difference over the last `finite_difference_ms` (the naive predictor's).
  std::array<core::Pose, 64> recent_{};
  std::size_t recent_count_ = 0;
  Eigen::Vector3d omega_fd_rad_s_ = Eigen::Vector3d::Zero();
  // Blending: the models scored at a short and a long horizon; in between, weights interpolate.
  std::array<HorizonScore, 2> scores_;
  std::array<core::Pose, 4> history_{};  // the newest samples, for the noise estimate
  std::size_t history_count_ = 0;
  double noise_rad_, noise_var_sum_;  // sensor noise per axis (estimated unless configured)
  Eigen::Vector3d velocity_mm_s_ = Eigen::Vector3d::Zero();
  std::size_t glitches_ = 0, repeats_ = 0;
  double interval_s_ = 0.0;  // the source's measured sample interval (kept over restarts)
  std::optional<core::TimestampNs> glitch_since_ns_;  // the first of the glitches now running
};

}  // namespace periscope::tracking
