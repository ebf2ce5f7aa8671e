// robotlink/src/robotlink_config.cpp — keys, ranges and docs of [robot], [robot.sim] and [safety].
#include "robotlink/robotlink_config.h"

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <utility>

#include "core/pose.h"
#include "robotlink/irb140_kinematics.h"

namespace periscope::robotlink {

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
  b.value("max_speed_mm_s", c.max_speed_mm_s, {1.0, 10000.0},
          "Largest camera speed, millimetres per second (above the IRB140's rated 2500: "
          "refused unless allow_unsafe_limits)");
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
          "Hold when the newest head pose is older than this, milliseconds (above 500: refused "
          "unless allow_unsafe_limits)");
  b.value("allow_unsafe_limits", c.allow_unsafe_limits,
          "Accept a workspace beyond the IRB140's reach, max_speed_mm_s above its rated TCP "
          "speed or stale_input_ms above 500; warned at start and shown in red on the HUD");
}

void bindRobotConfig(core::ConfigBinder& b, RobotConfig& c) {
  b.choice("mode", c.mode, kRobotModeNames,
           "Controller link: sim (embedded virtual controller), rapid (RAPID socket, "
           "TCPconnection.mod), egm (Externally Guided Motion, EGM.mod)");
  b.value("address", c.address,
          "rapid: the controller's address (IPv4, IPv6 or host name); egm: the local interface the "
          "robot sends to");
  b.value("rapid_port", c.rapid_port, {1, 65535}, "RAPID-socket TCP port (TCPconnection.mod)");
  b.value("egm_port", c.egm_port, {1, 65535}, "EGM UDP port of the sensor (Periscope)");
  b.value("connect_timeout_ms", c.connect_timeout_ms, {1, 10000},
          "rapid: give up one connection attempt after this long, milliseconds");
  b.value("reply_timeout_ms", c.reply_timeout_ms, {1, 10000},
          "rapid: no ack this long after a command drops the link (the robot holds)");
  b.value("reconnect_backoff_min_ms", c.reconnect_backoff_min_ms, {1, 10000},
          "rapid: first reconnect delay, doubled after each failure, milliseconds");
  b.value("reconnect_backoff_max_ms", c.reconnect_backoff_max_ms, {1, 60000},
          "rapid: longest reconnect delay, milliseconds");
  b.value("min_send_period_ms", c.min_send_period_ms, {0, 1000},
          "rapid: at most one command per this period, milliseconds");
  b.value("rapid_realtime_priority", c.rapid_realtime_priority, {0, 99},
          "rapid: SCHED_FIFO priority of the client thread, so a hold is sent at once on a busy "
          "machine (0: normal scheduling; without the right it says so once)");
  b.value("egm_target_timeout_ms", c.egm_target_timeout_ms, {1, 10000},
          "egm: a target older than this is not sent; the robot's own pose is echoed (hold)");
  b.value(
      "egm_robot_address", c.egm_robot_address,
      "egm: the controller's IPv4 or IPv6 address; datagrams from any other address are dropped "
      "and counted, never answered");
  b.value("egm_realtime_priority", c.egm_realtime_priority, {0, 99},
          "egm: SCHED_FIFO priority of the reply thread (0: normal scheduling); without the "
          "right to use it the thread says so once and runs at normal priority");
  b.value("workspace_min_mm", c.workspace_min_mm, {-9999.9, 9999.9},
          "Box tool0 must stay in, base frame, lower corner x, y, z, mm");
  b.value("workspace_max_mm", c.workspace_max_mm, {-9999.9, 9999.9},
          "Box tool0 must stay in, base frame, upper corner x, y, z, mm");
  auto s = b.section("sim", "The virtual IRC5 + IRB140 (periscope sim-robot, or mode = sim)");
  s.choice("protocol", c.sim.protocol, kSimProtocolNames,
           "What the virtual controller speaks: RAPID-socket server or EGM robot side");
  s.value("bind_address", c.sim.bind_address,
          "Interface the virtual controller's RAPID server binds (loopback unless told)");
  s.value("allowed_client", c.sim.allowed_client,
          "The only client address (numeric IPv4 or IPv6) the RAPID server serves; any other "
          "is answered R,0,client and closed");
  s.value("tick_ms", c.sim.tick_ms, {1, 100}, "Motion update and EGM send period, milliseconds");
  s.value("stale_command_ms", c.sim.stale_command_ms, {10, 60000},
          "rapid: no valid command this long stops the motion (watchdog), milliseconds");
  s.value("egm_timeout_ms", c.sim.egm_timeout_ms, {10, 60000},
          "egm: no sensor reply this long holds the robot (EGM_STOP_HOLD), milliseconds");
  s.value("egm_filter_hz", c.sim.egm_filter_hz, {0.1, 1000.0},
          "egm: first-order low-pass cut-off on the corrections (\\LpFilter), hertz");
  s.value("movel_min_ms", c.sim.movel_min_ms, {0.0, 10000.0},
          "MoveL duration lower bound, milliseconds (thesis Table 3: 61)");
  s.value("movel_max_ms", c.sim.movel_max_ms, {0.0, 10000.0},
          "MoveL duration upper bound, milliseconds (thesis Table 3: 209)");
  s.value("movel_fixed_ms", c.sim.movel_fixed_ms, {0.0, 10000.0},
          "MoveL settle time in zone fine, even for a zero-length move, milliseconds");
  s.value("movel_speed_mm_s", c.sim.movel_speed_mm_s, {1.0, 10000.0},
          "MoveL model: Cartesian speed, mm per second");
  s.value("movel_speed_deg_s", c.sim.movel_speed_deg_s, {1.0, 10000.0},
          "MoveL model: reorientation speed, degrees per second");
  s.choice("movel_zone", c.sim.movel_zone,
           {"fine", "z0", "z1", "z5", "z10", "z15", "z20", "z30", "z40", "z50", "z60", "z80",
            "z100", "z150", "z200"},
           "MoveL zonedata: fine (stop point, settles) or zN (fly-by: no settle, the next move "
           "starts within N mm of the target)");
  s.value("movel_fly_by_wait_ms", c.sim.movel_fly_by_wait_ms, {0.0, 10000.0},
          "Fly-by only: WaitTime between MoveLs the thesis needed (0.1 s), milliseconds");
  s.value("start_joints_deg", c.sim.start_joints_deg, {-400.0, 400.0},
          "Joints at start, J1..J6, degrees (thesis Setup: 0, 0, 0, 0, -80, -180)");
  s.value("tcp_log_file", c.sim.tcp_log_file,
          "Log of the actual tool0 pose, 'time_s x y z q1 q2 q3 q4' per tick; empty: none");
}

namespace {

// "[-810, -810, -200]"
std::string listText(const std::array<double, 3>& v) {
  return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]);
}

void requireBoxOrdered(const std::string& section, const std::array<double, 3>& min_mm,
                       const std::array<double, 3>& max_mm, core::ConfigErrors& errors) {
  std::string axes;
  for (std::size_t k = 0; k < 3; ++k)
    if (!(min_mm[k] < max_mm[k])) axes += (axes.empty() ? "" : ", ") + std::string(1, "xyz"[k]);
  errors.require(axes.empty(), section + ".workspace_min_mm",
                 "must be below " + section + ".workspace_max_mm on " + axes + " (" +
                     listText(min_mm) + " vs " + listText(max_mm) + ")");
}

}  // namespace

JointsRad jointsRad(const std::array<double, 6>& joints_deg) {
  JointsRad q;
  for (std::size_t i = 0; i < 6; ++i) q[i] = core::degToRad(joints_deg[i]);
  return q;
}

void validate(const SafetyConfig& c, core::ConfigErrors& errors) {
  requireBoxOrdered("safety", c.workspace_min_mm, c.workspace_max_mm, errors);
  errors.require(c.singularity_slowdown_condition < c.singularity_hold_condition,
                 "safety.singularity_slowdown_condition",
                 fmt::format("{} must be below safety.singularity_hold_condition ({})",
                             c.singularity_slowdown_condition, c.singularity_hold_condition));
}

std::vector<std::string> unsafeLimitProblems(const SafetyConfig& c, double camera_offset_mm) {
  std::vector<std::string> out;
  // The farthest the optical centre gets: the wrist centre's reach plus flange and camera.
  const double tool_mm = Irb140Geometry::kD6_mm + camera_offset_mm;
  const double horizontal_mm = kIrb140WristReach_mm + tool_mm;
  const double arm_mm = Irb140Geometry::kA2_mm + Irb140Geometry::kD4_mm + tool_mm;
  const double z_max_mm = Irb140Geometry::kD1_mm + arm_mm,
               z_min_mm = Irb140Geometry::kD1_mm - arm_mm;
  const std::string reach =
      fmt::format("{} mm to the wrist centre + {} mm flange + {:.0f} mm camera offset",
                  kIrb140WristReach_mm, Irb140Geometry::kD6_mm, camera_offset_mm);
  for (const auto& [key, box] : {std::pair{"safety.workspace_min_mm", c.workspace_min_mm},
                                 std::pair{"safety.workspace_max_mm", c.workspace_max_mm}}) {
    for (std::size_t k = 0; k < 2; ++k)
      if (std::abs(box[k]) > horizontal_mm)
        out.push_back(fmt::format(
            "{} = {}: {} = {} mm is beyond the IRB140's reach from the J1 axis (limit ±{:.0f} mm: "
            "{})",
            key, listText(box), "xy"[k], box[k], horizontal_mm, reach));
    if (box[2] > z_max_mm || box[2] < z_min_mm)
      out.push_back(fmt::format(
          "{} = {}: z = {} mm is beyond the IRB140's reach (limit {:.0f} to {:.0f} mm: the "
          "shoulder at {} mm ± {:.0f} mm of arm, flange and camera)",
          key, listText(box), box[2], z_min_mm, z_max_mm, Irb140Geometry::kD1_mm, arm_mm));
  }
  if (c.max_speed_mm_s > kIrb140RatedTcpSpeed_mm_s)
    out.push_back(fmt::format(
        "safety.max_speed_mm_s = {}: above the IRB140's rated TCP speed (limit {} mm/s)",
        c.max_speed_mm_s, kIrb140RatedTcpSpeed_mm_s));
  if (c.stale_input_ms > kMaxSafeStaleInput_ms)
    out.push_back(fmt::format(
        "safety.stale_input_ms = {}: the arm would follow a head pose this old (limit {} ms)",
        c.stale_input_ms, kMaxSafeStaleInput_ms));
  return out;
}

void validateLimits(const SafetyConfig& c, double camera_offset_mm, core::ConfigErrors& errors) {
  if (c.allow_unsafe_limits) return;
  for (const auto& line : unsafeLimitProblems(c, camera_offset_mm)) {
    const auto colon = line.find(": ");
    errors.add(line.substr(0, colon),
               line.substr(colon + 2) + "; set safety.allow_unsafe_limits = true to run anyway");
  }
}

void validate(const RobotConfig& c, core::ConfigErrors& errors) {
  requireBoxOrdered("robot", c.workspace_min_mm, c.workspace_max_mm, errors);
  errors.require(c.reconnect_backoff_min_ms <= c.reconnect_backoff_max_ms,
                 "robot.reconnect_backoff_min_ms",
                 fmt::format("{} is above robot.reconnect_backoff_max_ms ({})",
                             c.reconnect_backoff_min_ms, c.reconnect_backoff_max_ms));
  errors.require(c.sim.movel_min_ms <= c.sim.movel_max_ms, "robot.sim.movel_min_ms",
                 fmt::format("{} is above robot.sim.movel_max_ms ({})", c.sim.movel_min_ms,
                             c.sim.movel_max_ms));
  errors.require(withinLimits(jointsRad(c.sim.start_joints_deg)), "robot.sim.start_joints_deg",
                 "outside the IRB140's joint limits");
  if (c.mode == RobotMode::kRapid)
    errors.require(!c.address.empty(), "robot.address",
                   "is empty: robot.mode = \"rapid\" needs the controller's address");
  if (c.mode == RobotMode::kEgm) {
    errors.require(!c.address.empty(), "robot.address",
                   "is empty: robot.mode = \"egm\" needs the interface the robot sends to");
    errors.require(!c.egm_robot_address.empty(), "robot.egm_robot_address",
                   "is empty: robot.mode = \"egm\" answers only the controller's address");
  }
}

WorkspaceBox workspaceBox(const RobotConfig& c) {
  WorkspaceBox w;
  w.min_mm = {c.workspace_min_mm[0], c.workspace_min_mm[1], c.workspace_min_mm[2]};
  w.max_mm = {c.workspace_max_mm[0], c.workspace_max_mm[1], c.workspace_max_mm[2]};
  return w;
}

RapidClientOptions rapidClientOptions(const RobotConfig& c) {
  RapidClientOptions o;
  o.address = c.mode == RobotMode::kSim ? "127.0.0.1" : c.address;
  o.port = c.rapid_port;
  o.connect_timeout_ms = c.connect_timeout_ms;
  o.reply_timeout_ms = c.reply_timeout_ms;
  o.backoff_min_ms = c.reconnect_backoff_min_ms;
  o.backoff_max_ms = c.reconnect_backoff_max_ms;
  o.min_send_period_ms = c.min_send_period_ms;
  o.realtime_priority = c.rapid_realtime_priority;
  o.workspace = workspaceBox(c);
  return o;
}

EgmServerOptions egmServerOptions(const RobotConfig& c) {
  EgmServerOptions o;
  o.address = c.mode == RobotMode::kSim ? "127.0.0.1" : c.address;
  o.port = c.egm_port;
  o.target_timeout_ms = c.egm_target_timeout_ms;
  o.robot_address = c.mode == RobotMode::kSim ? "127.0.0.1" : c.egm_robot_address;
  o.realtime_priority = c.egm_realtime_priority;
  o.workspace = workspaceBox(c);
  return o;
}

VirtualControllerOptions virtualControllerOptions(const RobotConfig& c) {
  VirtualControllerOptions o;
  o.protocol = c.sim.protocol;
  o.bind_address = c.sim.bind_address;
  o.allowed_client = c.sim.allowed_client;
  o.rapid_port = c.rapid_port;
  o.egm_sensor_address = c.mode == RobotMode::kEgm ? c.address : "127.0.0.1";
  o.egm_sensor_port = c.egm_port;
  o.tick_ms = c.sim.tick_ms;
  o.stale_command_ms = c.sim.stale_command_ms;
  o.egm_timeout_ms = c.sim.egm_timeout_ms;
  o.egm_filter_hz = c.sim.egm_filter_hz;
  o.movel = {c.sim.movel_min_ms,        c.sim.movel_max_ms,
             c.sim.movel_fixed_ms,      c.sim.movel_speed_mm_s,
             c.sim.movel_speed_deg_s,   zoneRadiusMm(c.sim.movel_zone).value_or(0.0),
             c.sim.movel_fly_by_wait_ms};
  o.workspace = workspaceBox(c);
  o.start_joints_deg = c.sim.start_joints_deg;
  o.tcp_log_file = c.sim.tcp_log_file;
  return o;
}

}  // namespace periscope::robotlink
