// core/pose.cpp — quaternion normalisation, Z-Y-X Euler conversions and pose interpolation.
#include "core/pose.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace periscope::core {

Eigen::Isometry3d Pose::transform() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = orientation.toRotationMatrix();
  T.translation() = position_mm;
  return T;
}

Pose Pose::fromTransform(const Eigen::Isometry3d& T_mm, TimestampNs time_ns) {
  Pose p;
  p.position_mm = T_mm.translation();
  p.orientation = Eigen::Quaterniond(T_mm.rotation()).normalized();
  p.time_ns = time_ns;
  return p;
}

Result<Eigen::Quaterniond> normalizedQuaternion(const Eigen::Quaterniond& q) {
  const Eigen::Vector4d c = q.coeffs();
  if (!c.allFinite()) {
    std::ostringstream s;
    s << "quaternion (w=" << q.w() << ", x=" << q.x() << ", y=" << q.y() << ", z=" << q.z()
      << ") has a non-finite component";
    return Error{s.str()};
  }
  const double n = c.norm();
  if (n < 1e-9) {
    std::ostringstream s;
    s << "quaternion (w=" << q.w() << ", x=" << q.x() << ", y=" << q.y() << ", z=" << q.z()
      << ") has norm " << n << ", too close to zero to be a rotation";
    return Error{s.str()};
  }
  return Eigen::Quaterniond(c / n);
}

EulerZyxRad toEulerZyxRad(const Eigen::Quaterniond& q_in) {
  const Eigen::Matrix3d R = q_in.normalized().toRotationMatrix();
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin p.
  const double sp = std::clamp(-R(2, 0), -1.0, 1.0);
  EulerZyxRad e;
  e.pitch_rad = std::asin(sp);
  if (std::abs(sp) > 1.0 - 1e-12) {
    // Gimbal lock: roll and yaw rotate about the same axis; put it all in yaw.
    e.roll_rad = 0.0;
    e.yaw_rad = std::atan2(-R(0, 1), R(1, 1));
  } else {
    e.roll_rad = std::atan2(R(2, 1), R(2, 2));
    e.yaw_rad = std::atan2(R(1, 0), R(0, 0));
  }
  return e;
}

EulerZyxDeg toEulerZyxDeg(const Eigen::Quaterniond& q) {
  const EulerZyxRad r = toEulerZyxRad(q);
  return {radToDeg(r.roll_rad), radToDeg(r.pitch_rad), radToDeg(r.yaw_rad)};
}

Eigen::Quaterniond fromEulerZyx(const EulerZyxRad& e) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(e.yaw_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(e.pitch_rad, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(e.roll_rad, Eigen::Vector3d::UnitX()));
}

Eigen::Quaterniond fromEulerZyx(const EulerZyxDeg& e) {
  return fromEulerZyx(
      EulerZyxRad{degToRad(e.roll_deg), degToRad(e.pitch_deg), degToRad(e.yaw_deg)});
}

double angularDistanceRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.normalized().angularDistance(b.normalized());
}

Eigen::Vector3d rotationVector(const Eigen::Quaterniond& q_in) {
  const Eigen::Quaterniond q = q_in.w() < 0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return q.vec() * (2.0 * std::atan2(s, q.w()) / s);
}

Eigen::Quaterniond fromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12)
    return Eigen::Quaterniond(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

Pose interpolate(const Pose& a, const Pose& b, double t) {
  Pose p;
  p.position_mm = a.position_mm + t * (b.position_mm - a.position_mm);
  p.orientation = a.orientation.slerp(t, b.orientation);  // Eigen's slerp takes the short path
  p.time_ns = a.time_ns + static_cast<TimestampNs>(std::llround(t * double(b.time_ns - a.time_ns)));
  return p;
}

}  // namespace periscope::core
