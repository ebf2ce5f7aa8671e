// analysis/src/trace.cpp — pose lists to six-axis traces with unwrapped operator angles.
#include "analysis/trace.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace periscope::analysis {

std::string_view axisName(int axis) {
  static constexpr std::array<std::string_view, kAxisCount> kNames = {"x",    "y",     "z",
                                                                      "roll", "pitch", "yaw"};
  assert(axis >= 0 && axis < kAxisCount && "axisName: axis out of range");
  return kNames[static_cast<std::size_t>(axis)];
}

std::string_view axisUnit(int axis) {
  return axis < 3 ? "mm" : "deg";
}

OperatorAnglesDeg operatorAnglesDeg(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  // R = Ry(yaw) Rx(pitch) Rz(roll): R(1,2) = −sin pitch, R(0,2) / R(2,2) = tan yaw,
  // R(1,0) / R(1,1) = tan roll.
  const double sp = std::clamp(-R(1, 2), -1.0, 1.0);
  OperatorAnglesDeg a;
  a.pitch_deg = core::radToDeg(std::asin(sp));
  if (std::abs(sp) > 1.0 - 1e-12) {
    a.yaw_deg = core::radToDeg(std::atan2(-R(2, 0), R(0, 0)));
  } else {
    a.yaw_deg = core::radToDeg(std::atan2(R(0, 2), R(2, 2)));
    a.roll_deg = core::radToDeg(std::atan2(R(1, 0), R(1, 1)));
  }
  return a;
}

Eigen::Quaterniond fromOperatorAngles(const OperatorAnglesDeg& a) {
  return Eigen::Quaterniond(
      Eigen::AngleAxisd(core::degToRad(a.yaw_deg), Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(core::degToRad(a.pitch_deg), Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(core::degToRad(a.roll_deg), Eigen::Vector3d::UnitZ()));
}

void unwrapDegrees(std::vector<double>& angles_deg) {
  double shift = 0.0;
  for (std::size_t i = 1; i < angles_deg.size(); ++i) {
    const double raw = angles_deg[i] + shift;
    const double step = raw - angles_deg[i - 1];
    const double turns = std::round(step / 360.0);
    shift -= turns * 360.0;
    angles_deg[i] = raw - turns * 360.0;
  }
}

PoseTrace traceFromPoses(std::string name, std::span<const core::Pose> poses) {
  PoseTrace t;
  t.name = std::move(name);
  t.time_s.reserve(poses.size());
  for (auto& a : t.axis) a.reserve(poses.size());
  for (const core::Pose& p : poses) {
    t.time_s.push_back(core::nsToS(p.time_ns));
    const OperatorAnglesDeg e = operatorAnglesDeg(p.orientation);
    const double values[kAxisCount] = {p.position_mm.x(), p.position_mm.y(), p.position_mm.z(),
                                       e.roll_deg,        e.pitch_deg,       e.yaw_deg};
    for (int a = 0; a < kAxisCount; ++a) t.axis[static_cast<std::size_t>(a)].push_back(values[a]);
  }
  for (int a = 3; a < kAxisCount; ++a) unwrapDegrees(t.axis[static_cast<std::size_t>(a)]);
  return t;
}

}  // namespace periscope::analysis
