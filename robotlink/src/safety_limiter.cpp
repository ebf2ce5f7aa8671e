// robotlink/src/safety_limiter.cpp — rate, workspace, IK, joint-speed and singularity limits.
#include "robotlink/safety_limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace periscope::robotlink {
namespace {

constexpr double kMaxDtS = 0.1;  // a long pause never licenses a longer step than 100 ms worth

}  // namespace

std::string_view holdReasonName(HoldReason reason) {
  switch (reason) {
    case HoldReason::kNone:
      return "none";
    case HoldReason::kNoInput:
      return "no head pose yet";
    case HoldReason::kStaleInput:
      return "stale head pose";
    case HoldReason::kOutsideWorkspace:
      return "outside workspace box";
    case HoldReason::kTooCloseToBase:
      return "too close to the base";
    case HoldReason::kUnreachable:
      return "unreachable";
    case HoldReason::kJointLimits:
      return "joint limits";
    case HoldReason::kJointSpeed:
      return "joint speed";
    case HoldReason::kSingularity:
      return "near a singularity";
    case HoldReason::kVideoStall:
      return "video stalled";
    case HoldReason::kEnableReleased:
      return "enable released";
  }
  return "unknown";
}

core::Result<SafetyLimiter> SafetyLimiter::create(const SafetyConfig& config,
                                                  const Eigen::Isometry3d& T_flange_camera,
                                                  const JointsRad& start_joints) {
  // The configuration's own rules live in validate(); create adds what needs the arm.
  core::ConfigErrors errors;
  validate(config, errors);
  if (!errors.empty()) {
    std::string why;
    for (const std::string& line : errors.lines()) why += (why.empty() ? "" : "; ") + line;
    return core::Error{why};
  }
  if (!withinLimits(start_joints)) {
    return core::Error{"safety: start joints are outside the IRB140's joint limits"};
  }
  SafetyLimiter s;
  s.config_ = config;
  s.T_flange_camera_ = T_flange_camera;
  s.T_camera_flange_ = T_flange_camera.inverse();
  const Eigen::Isometry3d T_base_camera = irb140Forward(start_joints) * T_flange_camera;
  if (const HoldReason r = s.checkPlace(T_base_camera.translation()); r != HoldReason::kNone) {
    return core::Error{"safety: the start camera pose is " + std::string(holdReasonName(r)) +
                       " (check safety.workspace_*_mm and mapping.home_joints_deg)"};
  }
  s.last_.camera = core::Pose::fromTransform(T_base_camera);
  s.last_.joints = start_joints;
  s.last_.condition_number = irb140Singularity(start_joints).condition_number;
  return s;
}

HoldReason SafetyLimiter::checkPlace(const Eigen::Vector3d& p) const {
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (p[k] < config_.workspace_min_mm[i] || p[k] > config_.workspace_max_mm[i])
      return HoldReason::kOutsideWorkspace;
  }
  if (std::hypot(p.x(), p.y()) < config_.min_base_distance_mm) return HoldReason::kTooCloseToBase;
  return HoldReason::kNone;
}

double SafetyLimiter::speedScale(double condition) const {
  const double lo = config_.singularity_slowdown_condition;
  const double hi = config_.singularity_hold_condition;
  if (condition <= lo) return 1.0;
  // Never 0: a slow step away from the singularity must stay possible.
  return std::clamp(1.0 - (condition - lo) / (hi - lo), 0.1, 1.0);
}

LimitedTarget SafetyLimiter::hold(HoldReason reason, core::TimestampNs now_ns) {
  LimitedTarget out = last_;
  out.hold = true;
  out.reason = reason;
  out.camera.time_ns = now_ns;
  last_.camera.time_ns = now_ns;
  return out;
}

LimitedTarget SafetyLimiter::step(const std::optional<core::Pose>& desired,
                                  core::TimestampNs input_time_ns, core::TimestampNs now_ns) {
  const double dt_s =
      last_step_ns_ ? std::clamp(core::nsToS(now_ns - *last_step_ns_), 0.0, kMaxDtS) : 0.0;
  last_step_ns_ = now_ns;
  if (!desired) return hold(HoldReason::kNoInput, now_ns);
  if (core::nsToMs(now_ns - input_time_ns) > config_.stale_input_ms) {
    return hold(HoldReason::kStaleInput, now_ns);
  }

  // 1. Cut the step to the translation and rotation limits (scaled near singularities).
  const double scale = speedScale(last_.condition_number);
  const double max_mm =
      scale * std::min(config_.max_step_translation_mm, config_.max_speed_mm_s * dt_s);
  const double max_rad = scale * core::degToRad(std::min(config_.max_step_rotation_deg,
                                                         config_.max_rotation_speed_deg_s * dt_s));
  const Eigen::Vector3d from_p = last_.camera.position_mm;
  const Eigen::Quaterniond from_q = last_.camera.orientation;
  Eigen::Vector3d d = desired->position_mm - from_p;
  if (d.norm() > max_mm) d *= max_mm / d.norm();
  const double angle = core::angularDistanceRad(from_q, desired->orientation);
  const double frac_rot = angle > max_rad ? max_rad / angle : 1.0;
  const Eigen::Quaterniond full_q = from_q.slerp(frac_rot, desired->orientation).normalized();

  // 2..4. Place, IK and joint speeds; shorten the step (towards `from`) while joints are too
  // fast, a few times at most.
  const JointLimits& lim = irb140Limits();
  double f = 1.0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    core::Pose cand;
    cand.position_mm = from_p + f * d;
    cand.orientation = from_q.slerp(f, full_q).normalized();
    if (const HoldReason r = checkPlace(cand.position_mm); r != HoldReason::kNone)
      return hold(r, now_ns);
    const Eigen::Isometry3d T_base_flange = cand.transform() * T_camera_flange_;
    const auto q = irb140NearestSolution(T_base_flange, last_.joints);
    if (!q) {
      return hold(irb140Inverse(T_base_flange).count == 0 ? HoldReason::kUnreachable
                                                          : HoldReason::kJointLimits,
                  now_ns);
    }
    double ratio = 0.0;
    for (std::size_t j = 0; j < 6; ++j) {
      const double allowed = config_.joint_speed_fraction * lim.max_speed_rad_s[j] * dt_s;
      const double moved = std::abs((*q)[j] - last_.joints[j]);
      ratio = std::max(ratio, moved <= 1e-12  ? 0.0
                              : allowed > 0.0 ? moved / allowed
                                              : std::numeric_limits<double>::infinity());
    }
    if (ratio > 1.0) {
      if (!std::isfinite(ratio) || attempt == 4) return hold(HoldReason::kJointSpeed, now_ns);
      f *= 0.9 / ratio;  // joint motion is close to linear in a short step
      continue;
    }
    // 5. Singularities: hold unless the step moves away.
    const SingularityMeasure m = irb140Singularity(*q);
    const bool too_singular = m.condition_number >= config_.singularity_hold_condition &&
                              m.condition_number > last_.condition_number;
    const double margin = core::degToRad(config_.wrist_margin_deg);
    const bool wrist =
        m.wrist_margin_rad < margin && m.wrist_margin_rad < std::abs(last_.joints[4]);
    if (too_singular || wrist) return hold(HoldReason::kSingularity, now_ns);

    last_.camera = cand;
    last_.camera.time_ns = now_ns;
    last_.joints = *q;
    last_.hold = false;
    last_.reason = HoldReason::kNone;
    last_.speed_scale = scale;
    last_.condition_number = m.condition_number;
    return last_;
  }
  return hold(HoldReason::kJointSpeed, now_ns);
}

}  // namespace periscope::robotlink
