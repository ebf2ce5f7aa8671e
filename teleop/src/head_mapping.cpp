// teleop/src/head_mapping.cpp — HMD-to-base axes, camera tool frame, recentring.
#include "teleop/head_mapping.h"

namespace periscope::teleop {

const Eigen::Matrix3d& R_base_hmd() {
  // Columns: HMD x (right) = base −y, HMD y (up) = base +z, HMD z (back) = base −x.
  static const Eigen::Matrix3d r = [] {
    Eigen::Matrix3d m;
    m.col(0) = -Eigen::Vector3d::UnitY();
    m.col(1) = Eigen::Vector3d::UnitZ();
    m.col(2) = -Eigen::Vector3d::UnitX();
    return m;
  }();
  return r;
}

Eigen::Isometry3d cameraToolFrame(const MappingConfig& c) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      core::fromEulerZyx(core::EulerZyxDeg{c.camera_euler_zyx_deg[2], c.camera_euler_zyx_deg[1],
                                           c.camera_euler_zyx_deg[0]})
          .toRotationMatrix();
  T.translation() =
      Eigen::Vector3d(c.camera_offset_mm[0], c.camera_offset_mm[1], c.camera_offset_mm[2]);
  return T;
}

core::Result<HeadToRobotMapping> HeadToRobotMapping::create(const MappingConfig& config) {
  HeadToRobotMapping m;
  m.config_ = config;
  for (std::size_t j = 0; j < 6; ++j) m.home_joints_[j] = core::degToRad(config.home_joints_deg[j]);
  if (!robotlink::withinLimits(m.home_joints_)) {
    return core::Error{"mapping.home_joints_deg is outside the IRB140's joint limits"};
  }
  m.T_flange_camera_ = cameraToolFrame(config);
  m.T_base_camera_home_ = robotlink::irb140Forward(m.home_joints_) * m.T_flange_camera_;
  return m;
}

void HeadToRobotMapping::recentre(const core::Pose& head) {
  ref_ = head;
}

core::Pose HeadToRobotMapping::map(const core::Pose& head) {
  if (!ref_) recentre(head);
  return *mapCentred(head);
}

std::optional<core::Pose> HeadToRobotMapping::mapCentred(const core::Pose& head) const {
  if (!ref_) return std::nullopt;
  const Eigen::Matrix3d& M = R_base_hmd();
  core::Pose out;
  out.time_ns = head.time_ns;
  out.position_mm = T_base_camera_home_.translation();
  if (config_.follow_translation) {
    out.position_mm += config_.translation_scale * (M * (head.position_mm - ref_->position_mm));
  }
  Eigen::Matrix3d R = T_base_camera_home_.linear();
  if (config_.follow_rotation) {
    const Eigen::Matrix3d head_delta =
        (head.orientation * ref_->orientation.conjugate()).toRotationMatrix();
    R = M * head_delta * M.transpose() * R;
  }
  out.orientation = Eigen::Quaterniond(R).normalized();
  return out;
}

}  // namespace periscope::teleop
