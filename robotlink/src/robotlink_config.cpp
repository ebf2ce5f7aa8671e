// robotlink/src/robotlink_config.cpp — keys, ranges and docs of the robot-link config sections.
#include "robotlink/robotlink_config.h"

namespace periscope::robotlink {

void bindPoseConfig(core::ConfigBinder& b, PoseConfig& c) {
  b.choice("source", c.source, {"openhmd", "log", "synthetic", "openxr"},
           "Head pose source: a headset through OpenHMD, a recorded log, generated motion, or "
           "the OpenXR runtime (with display.mode = \"openxr\")");
  b.value("openhmd_device_index", c.openhmd_device_index, {0, 63},
          "openhmd: device index in OpenHMD's probe list (used when the name is empty)");
  b.value("openhmd_device_name", c.openhmd_device_name,
          "openhmd: pick the first device whose product name contains this text");
  b.value("log_file", c.log_file,
          "log: pose log to replay (periscope record-pose CSV or the thesis's format)");
  b.choice("log_mode", c.log_mode, {"realtime", "stepped"},
           "log: follow the clock, or advance log_step_ms per read (tests, analysis)");
  b.value("log_step_ms", c.log_step_ms, {0.1, 1000.0}, "log: replay step per read in stepped mode");
  b.value("log_loop", c.log_loop, "log: start again at the end instead of holding the last pose");
  b.value("synthetic_seed", c.synthetic_seed, {0, INT64_MAX},
          "synthetic: seed; the same seed gives the same motion");
  b.value("synthetic_fast_segments", c.synthetic_fast_segments,
          "synthetic: add quick head turns to the slow natural motion");
  b.value("synthetic_peak_speed_deg_s", c.synthetic_peak_speed_deg_s, {10.0, 1000.0},
          "synthetic: peak angular speed of the quick turns, degrees per second");
  b.value("synthetic_dropouts", c.synthetic_dropouts,
          "synthetic: seeded tracking dropouts (50-400 ms with no fresh sample)");
  b.value("synthetic_noise_deg", c.synthetic_noise_deg, {0.0, 5.0},
          "synthetic: orientation noise per sample, degrees (1 sigma)");
  b.value("synthetic_rate_hz", c.synthetic_rate_hz, {10.0, 2000.0},
          "synthetic: sample rate of the imitated tracker, hertz");
}

void bindPredictionConfig(core::ConfigBinder& b, PredictionConfig& c) {
  b.value("horizon_ms", c.horizon_ms, {0.0, 100.0},
          "How far ahead the head pose is extrapolated, milliseconds (thesis best: 40)");
  b.value("use_acceleration", c.use_acceleration,
          "Extrapolate with constant angular acceleration instead of constant velocity");
  b.value("smoothing_ms", c.smoothing_ms, {0.0, 200.0},
          "Time constant of the velocity estimate's low-pass filter, milliseconds");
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

void bindSafetyConfig(core::ConfigBinder& b, SafetyConfig& c) {
  b.value("workspace_min_mm", c.workspace_min_mm, {-2000.0, 2000.0},
          "Lower corner [x, y, z] of the camera's allowed box, base frame, millimetres");
  b.value("workspace_max_mm", c.workspace_max_mm, {-2000.0, 2000.0},
          "Upper corner [x, y, z] of the camera's allowed box, base frame, millimetres");
  b.value("min_base_distance_mm", c.min_base_distance_mm, {0.0, 1000.0},
          "Minimum horizontal distance of the camera from the J1 axis, millimetres");
  b.value("max_step_translation_mm", c.max_step_translation_mm, {0.01, 200.0},
          "Largest camera translation between two targets, millimetres");
  b.value("max_step_rotation_deg", c.max_step_rotation_deg, {0.01, 90.0},
          "Largest camera rotation between two targets, degrees");
  b.value("max_speed_mm_s", c.max_speed_mm_s, {1.0, 2500.0},
          "Largest camera speed, millimetres per second");
  b.value("max_rotation_speed_deg_s", c.max_rotation_speed_deg_s, {1.0, 1000.0},
          "Largest camera angular speed, degrees per second");
  b.value("joint_speed_fraction", c.joint_speed_fraction, {0.01, 1.0},
          "Fraction of the IRB140's maximum joint speeds a target may demand");
  b.value("singularity_slowdown_condition", c.singularity_slowdown_condition, {2.0, 1e6},
          "Jacobian condition number where speeds start to scale down");
  b.value("singularity_hold_condition", c.singularity_hold_condition, {2.0, 1e6},
          "Jacobian condition number at which targets hold unless moving away");
  b.value("wrist_margin_deg", c.wrist_margin_deg, {0.0, 45.0},
          "Hold when |J5| falls below this (wrist singularity) unless moving away, degrees");
  b.value("stale_input_ms", c.stale_input_ms, {1.0, 5000.0},
          "Hold when the newest head pose is older than this, milliseconds");
}

}  // namespace periscope::robotlink
