// core/pose.h — timestamped rigid poses (millimetres, unit quaternions) and Euler conversions.
//
// Conventions (docs/frames.md has the figure):
// - Transforms are named T_a_b: p_a = T_a_b * p_b (Monado's convention).
// - Positions are millimetres; orientations are unit quaternions (w, x, y, z).
// - Euler angles are Z-Y-X (yaw about z, then pitch about the new y, then roll about the new x):
//   R = Rz(yaw) * Ry(pitch) * Rx(roll). This is ABB RAPID's OrientZYX/EulerZYX order, so robot
//   logs and the thesis's roll/pitch/yaw plots compare directly. Pitch is returned in
//   [-90, 90] degrees, yaw and roll in (-180, 180]; at pitch = ±90 (gimbal lock) roll is 0 and
//   yaw carries the whole rotation about the vertical.
#pragma once

#include <Eigen/Geometry>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::core {

struct EulerZyxDeg {
  double roll_deg = 0.0;   // about x
  double pitch_deg = 0.0;  // about y
  double yaw_deg = 0.0;    // about z
};

struct EulerZyxRad {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

struct Pose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // unit
  TimestampNs time_ns = 0;  // when this pose was true (sampled or commanded), on core::Clock

  Eigen::Isometry3d transform() const;  // translation in mm
  static Pose fromTransform(const Eigen::Isometry3d& T_mm, TimestampNs time_ns = 0);
};

// Returns q / |q|, or an error if q is zero, tiny (|q| < 1e-9) or has a non-finite component.
Result<Eigen::Quaterniond> normalizedQuaternion(const Eigen::Quaterniond& q);

EulerZyxRad toEulerZyxRad(const Eigen::Quaterniond& q);
EulerZyxDeg toEulerZyxDeg(const Eigen::Quaterniond& q);
Eigen::Quaterniond fromEulerZyx(const EulerZyxRad& e);
Eigen::Quaterniond fromEulerZyx(const EulerZyxDeg& e);

// Smallest rotation angle between two orientations, radians in [0, pi].
double angularDistanceRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Rotation vector (axis · angle, angle in [0, pi]) of a unit quaternion, and back: the
// logarithm and exponential maps the predictors and the motion corpus work in.
Eigen::Vector3d rotationVector(const Eigen::Quaterniond& q);
Eigen::Quaterniond fromRotationVector(const Eigen::Vector3d& v);

// Interpolates a..b at t in [0, 1]: linear in position and time, shortest-path slerp in
// orientation.
Pose interpolate(const Pose& a, const Pose& b, double t);

constexpr double kPi = 3.14159265358979323846;
constexpr double degToRad(double deg) {
  return deg * kPi / 180.0;
}
constexpr double radToDeg(double rad) {
  return rad * 180.0 / kPi;
}

}  // namespace periscope::core
