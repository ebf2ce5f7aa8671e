// analysis/trace.h — a pose log as six time series: x, y, z (mm), roll, pitch, yaw (deg).
//
// This is the thesis's V[t] = [x, y, z, roll, pitch, yaw] (eq. 4–5), with the angles in the
// operator's terms: poses are first expressed in the HMD frame's axes (x right, y up, z back,
// docs/frames.md) and R = Ry(yaw) · Rx(pitch) · Rz(roll): yaw about the up axis first (positive:
// turn left), then pitch about the head's right axis (positive: look up), then roll about the
// head's back axis (positive: tilt to the left). The only singularity is looking straight up or
// down (pitch ±90°), never a head turn; yaw is unwrapped, so a turn past ±180° stays continuous
// and interpolates and integrates correctly.
#pragma once

#include <Eigen/Geometry>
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

struct OperatorAnglesDeg {
  double roll_deg = 0.0;   // about the head's back axis (z), last
  double pitch_deg = 0.0;  // about the head's right axis (x), second; in [-90, 90]
  double yaw_deg = 0.0;    // about the up axis (y), first; in (-180, 180]
};

// `q` in a frame with the HMD's axes. At pitch ±90° roll is 0 and yaw takes the whole turn.
OperatorAnglesDeg operatorAnglesDeg(const Eigen::Quaterniond& q);
Eigen::Quaterniond fromOperatorAngles(const OperatorAnglesDeg& angles);

struct PoseTrace {
  std::string name;                                    // e.g. "head_pose.csv"
  std::vector<double> time_s;                          // strictly increasing, core::Clock seconds
  std::array<std::vector<double>, kAxisCount> axis{};  // one value per time_s

  std::size_t size() const { return time_s.size(); }
};

// Converts poses (time-ordered, strictly increasing time_ns, HMD axes) to a trace; yaw, pitch
// and roll unwrapped.
PoseTrace traceFromPoses(std::string name, std::span<const core::Pose> poses);

// Adds multiples of 360° so successive samples differ by at most 180°.
void unwrapDegrees(std::vector<double>& angles_deg);

}  // namespace periscope::analysis
