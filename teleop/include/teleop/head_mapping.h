// teleop/head_mapping.h — the operator's head pose to the camera target in the robot base.
//
// Frames (docs/frames.md has the table): HMD/tracker frame x right, y up, z back; robot base
// x forward, y left, z up; camera frame like the HMD (x right, y up, looks along −z), its origin
// the optical centre, fixed to tool0 by T_flange_camera. R_base_hmd takes HMD axes to base axes.
//
// Recentring (the thesis's offset handling, eq. 17–19, done once instead of per axis): the head
// pose at recentre time maps to the camera's home pose T_base_camera_home = FK(home joints) ·
// T_flange_camera. Afterwards
//   p_camera = p_home + scale · R_base_hmd · (p_head − p_head_ref)
//   R_camera = (R_base_hmd · R_head · R_head_refᵀ · R_base_hmdᵀ) · R_home
// i.e. the head's rotation since recentring, expressed in the base frame, turns the camera about
// its own optical centre. One thread (mapCentred() is const); value type.
#pragma once

#include <optional>

#include "core/pose.h"
#include "core/result.h"
#include "robotlink/irb140_kinematics.h"
#include "teleop/mapping_config.h"

namespace periscope::teleop {

const Eigen::Matrix3d& R_base_hmd();
Eigen::Isometry3d cameraToolFrame(const MappingConfig& config);  // T_flange_camera

class HeadToRobotMapping {
 public:
  // Fails if the home joints are outside the IRB140's limits.
  static core::Result<HeadToRobotMapping> create(const MappingConfig& config);

  void recentre(const core::Pose& head);  // this head pose ↦ the home camera pose
  bool centred() const { return ref_.has_value(); }
  // Camera optical centre in the base frame; time_ns copied from `head`. Recentres on the first
  // call if recentre() was never called.
  core::Pose map(const core::Pose& head);
  // The same without recentring: nullopt until recentre() was called. Any number of readers
  // of one (unchanging) mapping.
  std::optional<core::Pose> mapCentred(const core::Pose& head) const;

  const Eigen::Isometry3d& T_flange_camera() const { return T_flange_camera_; }
  const Eigen::Isometry3d& T_base_camera_home() const { return T_base_camera_home_; }
  const robotlink::JointsRad& homeJoints() const { return home_joints_; }

 private:
  HeadToRobotMapping() = default;
  MappingConfig config_;
  robotlink::JointsRad home_joints_{};
  Eigen::Isometry3d T_flange_camera_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_camera_home_ = Eigen::Isometry3d::Identity();
  std::optional<core::Pose> ref_;
};

}  // namespace periscope::teleop
