// analysis/trace.h — a pose log as six time series: x, y, z (mm), roll, pitch, yaw (deg).
//
// This is the thesis's V[t] = [x, y, z, roll, pitch, yaw] (eq. 4–5). Angles are Z-Y-X Euler
// (core/pose.h) and unwrapped, so a yaw passing ±180° stays continuous and interpolates and
// integrates correctly.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/pose.h"

namespace periscope::analysis {

constexpr int kAxisCount = 6;
enum class Axis { kX = 0, kY, kZ, kRoll, kPitch, kYaw };

std::string_view axisName(int axis);  // "x", "y", "z", "roll", "pitch", "yaw"
std::string_view axisUnit(int axis);  // "mm" or "deg"

struct PoseTrace {
  std::string name;                                    // e.g. "head_pose.csv"
  std::vector<double> time_s;                          // strictly increasing, core::Clock seconds
  std::array<std::vector<double>, kAxisCount> axis{};  // one value per time_s

  std::size_t size() const { return time_s.size(); }
};

// Converts poses (time-ordered, strictly increasing time_ns) to a trace; angles unwrapped.
PoseTrace traceFromPoses(std::string name, std::span<const core::Pose> poses);

// Adds multiples of 360° so successive samples differ by at most 180°.
void unwrapDegrees(std::vector<double>& angles_deg);

}  // namespace periscope::analysis
