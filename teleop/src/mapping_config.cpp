// teleop/src/mapping_config.cpp — keys, ranges and docs of the [mapping] section.
#include "teleop/mapping_config.h"

#include "robotlink/irb140_kinematics.h"
#include "robotlink/robotlink_config.h"

namespace periscope::teleop {

void validate(const MappingConfig& c, core::ConfigErrors& errors) {
  errors.require(robotlink::withinLimits(robotlink::jointsRad(c.home_joints_deg)),
                 "mapping.home_joints_deg", "outside the IRB140's joint limits");
}

void bindMappingConfig(core::ConfigBinder& b, MappingConfig& c) {
  b.value("translation_scale", c.translation_scale, {0.0, 5.0},
          "Robot millimetres per head millimetre");
  b.value("follow_translation", c.follow_translation, "Move the camera with head translation");
  b.value("follow_rotation", c.follow_rotation, "Turn the camera with head rotation");
  b.value("home_joints_deg", c.home_joints_deg, {-400.0, 400.0},
          "Joints J1..J6 of the home pose that recentring maps the head to, degrees");
  b.value("camera_offset_mm", c.camera_offset_mm, {-500.0, 500.0},
          "Camera optical centre in the flange (tool0) frame, millimetres");
  b.value("camera_euler_zyx_deg", c.camera_euler_zyx_deg, {-360.0, 360.0},
          "Camera axes in tool0 as Z-Y-X Euler [yaw, pitch, roll], degrees (docs/frames.md)");
}

}  // namespace periscope::teleop
