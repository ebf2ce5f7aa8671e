// robotlink/telemetry_records.h — head_pose.csv and robot_target.csv rows (docs/telemetry.md).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "core/pose.h"
#include "core/telemetry.h"
#include "robotlink/safety_limiter.h"

namespace periscope::robotlink {

// One head pose sample in the HMD frame.
struct HeadPoseRecord {
  static constexpr std::array<std::string_view, 8> kColumns{"time_ns", "x_mm", "y_mm", "z_mm",
                                                            "qw",      "qx",   "qy",   "qz"};
  core::Pose pose;
  std::array<core::TelemetryValue, 8> row() const {
    const auto& p = pose.position_mm;
    const auto& q = pose.orientation;
    return {pose.time_ns, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
  }
};

// One target after mapping and the safety limiter: camera optical centre in the base frame.
struct RobotTargetRecord {
  static constexpr std::array<std::string_view, 11> kColumns{
      "time_ns",   "seq_index",       "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz",
      "hold_flag", "hold_reason_code"};
  std::int64_t seq_index = 0;
  LimitedTarget target;
  std::array<core::TelemetryValue, 11> row() const {
    const auto& c = target.camera;
    const auto& p = c.position_mm;
    const auto& q = c.orientation;
    return {c.time_ns,
            seq_index,
            p.x(),
            p.y(),
            p.z(),
            q.w(),
            q.x(),
            q.y(),
            q.z(),
            target.hold,
            static_cast<int>(target.reason)};
  }
};

}  // namespace periscope::robotlink
