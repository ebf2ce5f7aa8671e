// robotlink/robot_telemetry.h — the robot link's telemetry records (docs/telemetry.md).
#pragma once

#include <array>
#include <string_view>

#include "core/clock.h"
#include "core/telemetry.h"

namespace periscope::robotlink {

// robot_state_code in commands.csv: >= 0 the ack's state (0 holding, 1 moving, >= 100 controller
// error); a rejected command gives -(RapidReject code); no reply in time gives kNoReplyStateCode.
constexpr int kNoReplyStateCode = -100;

// commands.csv: one row per command sent to the controller.
struct CommandRecord {
  static constexpr std::array<std::string_view, 5> kColumns{"seq_index", "send_ns", "reply_ns",
                                                            "round_trip_ms", "robot_state_code"};
  std::int64_t seq_index = 0;
  core::TimestampNs send_ns = 0;
  core::TimestampNs reply_ns = 0;  // 0: no reply
  double round_trip_ms = -1.0;     // -1: no reply
  int robot_state_code = 0;
  std::array<core::TelemetryValue, 5> row() const {
    return {seq_index, send_ns, reply_ns, round_trip_ms, robot_state_code};
  }
};

// robot_state.csv: robot feedback, actual pose in the base frame (mm, unit quaternion, degrees).
struct RobotStateRecord {
  static constexpr std::array<std::string_view, 14> kColumns{
      "time_ns", "x_mm",   "y_mm",   "z_mm",   "qw",     "qx",     "qy",
      "qz",      "j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"};
  core::TimestampNs time_ns = 0;
  std::array<double, 3> position_mm{};
  std::array<double, 4> quaternion_wxyz{1.0, 0.0, 0.0, 0.0};
  std::array<double, 6> joints_deg{};
  std::array<core::TelemetryValue, 14> row() const {
    return {time_ns,
            position_mm[0],
            position_mm[1],
            position_mm[2],
            quaternion_wxyz[0],
            quaternion_wxyz[1],
            quaternion_wxyz[2],
            quaternion_wxyz[3],
            joints_deg[0],
            joints_deg[1],
            joints_deg[2],
            joints_deg[3],
            joints_deg[4],
            joints_deg[5]};
  }
};

}  // namespace periscope::robotlink
