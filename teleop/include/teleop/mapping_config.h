// teleop/mapping_config.h — the [mapping] section: how the head pose maps to the camera target
// (teleop/head_mapping.h).
//
// Values are range-checked once by the binder; the code behind them assumes they are valid.
#pragma once

#include <array>

#include "core/config.h"

namespace periscope::teleop {

struct MappingConfig {
  double translation_scale = 1.0;  // robot mm per head mm
  bool follow_translation = true;
  bool follow_rotation = true;
  // Home joints the camera starts at and recentring maps the head to (thesis `Setup`).
  std::array<double, 6> home_joints_deg{0, 0, 0, 0, -80, -180};
  // T_flange_camera: the camera's optical centre in tool0 (mm) and its axes (Z-Y-X Euler,
  // degrees). The camera frame has the HMD's axes: x right, y up, z back (looks along −z).
  // Defaults: the camera looks along −x of tool0, up along tool0 z (docs/frames.md).
  std::array<double, 3> camera_offset_mm{0, 0, 50};
  std::array<double, 3> camera_euler_zyx_deg{90, 0, 90};  // yaw, pitch, roll
};
void bindMappingConfig(core::ConfigBinder& b, MappingConfig& c);
// Cross-field rules of [mapping]: the home joints within the IRB140's limits.
void validate(const MappingConfig& c, core::ConfigErrors& errors);

}  // namespace periscope::teleop
