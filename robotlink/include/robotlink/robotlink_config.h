// robotlink/robotlink_config.h — the [robot] section (which controller protocol, where, timeouts),
// [robot.sim], the virtual controller's motion model, and [safety], the limiter's bounds.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/config.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid_client.h"
#include "robotlink/virtual_controller.h"

namespace periscope::robotlink {

// How Periscope reaches the controller.
enum class RobotMode {
  kSim,    // the embedded virtual controller on loopback
  kRapid,  // RAPID socket, TCPconnection.mod
  kEgm,    // Externally Guided Motion, EGM.mod
};
inline constexpr core::EnumNames<RobotMode, 3> kRobotModeNames{
    {{"sim", RobotMode::kSim}, {"rapid", RobotMode::kRapid}, {"egm", RobotMode::kEgm}}};
// What the virtual controller speaks (robot.sim.protocol).
using SimProtocol = VirtualControllerOptions::Protocol;
inline constexpr core::EnumNames<SimProtocol, 2> kSimProtocolNames{
    {{"rapid", SimProtocol::kRapid}, {"egm", SimProtocol::kEgm}}};

struct SafetyConfig {
  // Workspace box for the camera's optical centre, robot base frame, mm.
  std::array<double, 3> workspace_min_mm{150, -450, 250};
  std::array<double, 3> workspace_max_mm{700, 450, 1000};
  double min_base_distance_mm = 250.0;  // from the J1 axis, horizontally
  double max_step_translation_mm = 10.0;
  double max_step_rotation_deg = 8.0;
  double max_speed_mm_s = 500.0;
  double max_rotation_speed_deg_s = 250.0;
  double joint_speed_fraction = 0.9;             // of the IRB140's maximum joint speeds
  double singularity_slowdown_condition = 40.0;  // speed scaling starts here
  double singularity_hold_condition = 80.0;      // hold (unless moving away)
  double wrist_margin_deg = 5.0;                 // |J5| below this: hold (unless moving away)
  double stale_input_ms = 100.0;                 // no fresh head pose this long: hold
  // Limits beyond the arm (unsafeLimitProblems) are refused unless this is true; then they are
  // warned at start and shown in red on the HUD for the whole run.
  bool allow_unsafe_limits = false;
};
void bindSafetyConfig(core::ConfigBinder& b, SafetyConfig& c);
// What the binder cannot check one key at a time: each workspace axis min below max, the
// singularity slowdown below the hold.
void validate(const SafetyConfig& c, core::ConfigErrors& errors);

// What the limits may not exceed without safety.allow_unsafe_limits.
// The IRB140 reaches 810 mm to the wrist centre (axis 5) from the J1 axis: a1 + a2 + d4 of
// irb140_kinematics.h (70 + 360 + 380), the thesis's "total reach of 810mm" (§3.1.1); the
// camera's optical centre adds the wrist-to-flange length d6 and the camera offset.
inline constexpr double kIrb140WristReach_mm = 810.0;
// ABB's product specification for the IRB 140 gives a maximum TCP velocity of 2.5 m/s.
inline constexpr double kIrb140RatedTcpSpeed_mm_s = 2500.0;
inline constexpr double kMaxSafeStaleInput_ms = 500.0;
// Each limit beyond those, as "<key> = <value>: <why> (limit <limit>)", none when all are
// within. `camera_offset_mm`: the optical centre's distance from the flange (mapping).
std::vector<std::string> unsafeLimitProblems(const SafetyConfig& c, double camera_offset_mm);
// Adds each of unsafeLimitProblems as an error unless c.allow_unsafe_limits.
void validateLimits(const SafetyConfig& c, double camera_offset_mm, core::ConfigErrors& errors);

struct RobotSimConfig {
  SimProtocol protocol = SimProtocol::kRapid;  // RAPID-socket server, or EGM robot side
  std::string bind_address = "127.0.0.1";      // the RAPID server's interface
  std::string allowed_client = "127.0.0.1";    // the only host the RAPID server lets in
  int tick_ms = 4;
  int stale_command_ms = 500;
  int egm_timeout_ms = 100;
  double egm_filter_hz = 20.0;
  double movel_min_ms = 61.0;   // thesis Table 3
  double movel_max_ms = 209.0;  // thesis Table 3
  double movel_fixed_ms = 61.0;
  double movel_speed_mm_s = 400.0;
  double movel_speed_deg_s = 150.0;
  std::string movel_zone = "fine";      // RAPID zonedata: fine, z1, z5, z10, ... (movel_model.h)
  double movel_fly_by_wait_ms = 100.0;  // WaitTime between fly-by MoveLs (thesis §4.9.5)
  std::array<double, 6> start_joints_deg{0, 0, 0, 0, -80, -180};
  std::string tcp_log_file;  // empty: no log
};

struct RobotConfig {
  RobotMode mode = RobotMode::kSim;
  std::string address = "127.0.0.1";  // rapid: the controller; egm: the interface to bind
  int rapid_port = 1025;
  int egm_port = 6511;
  int connect_timeout_ms = 200;
  int reply_timeout_ms = 300;
  int reconnect_backoff_min_ms = 20;
  int reconnect_backoff_max_ms = 320;
  int min_send_period_ms = 4;
  int egm_target_timeout_ms = 100;
  std::string egm_robot_address = "127.0.0.1";  // egm: the only peer answered (the IRC5)
  int egm_realtime_priority = 20;               // egm: SCHED_FIFO of the reply thread; 0 off
  int rapid_realtime_priority = 20;             // rapid: SCHED_FIFO of the client thread; 0 off
  std::array<double, 3> workspace_min_mm{-810, -810, -200};  // tool0, base frame
  std::array<double, 3> workspace_max_mm{810, 810, 1200};
  RobotSimConfig sim;
};

void bindRobotConfig(core::ConfigBinder& b, RobotConfig& c);
// Cross-field rules of [robot] and [robot.sim]: workspace min below max on each axis, backoff
// min <= max, MoveL min <= max, start joints within the IRB140's limits, a real controller's
// addresses given.
void validate(const RobotConfig& c, core::ConfigErrors& errors);

// Joints in degrees, as the config writes them, to radians.
JointsRad jointsRad(const std::array<double, 6>& joints_deg);

WorkspaceBox workspaceBox(const RobotConfig& c);
RapidClientOptions rapidClientOptions(const RobotConfig& c);
EgmServerOptions egmServerOptions(const RobotConfig& c);
// The sim's RAPID server listens on rapid_port; its EGM side sends to address:egm_port.
VirtualControllerOptions virtualControllerOptions(const RobotConfig& c);

}  // namespace periscope::robotlink
