// robotlink/irb140_kinematics.h — ABB IRB140 forward and closed-form inverse kinematics.
//
// Joints are J1..J6 exactly as the IRC5 counts them (RAPID jointtarget order, signs and zeros),
// in radians. At all-zero joints the upper arm is vertical, the forearm horizontal along base +x
// and the flange (tool0) sits at (515, 0, 712) mm with its z axis along base +x, i.e. tool0's
// orientation is a +90° rotation about base y (RAPID shows [0.707107, 0, 0.707107, 0]).
//
// Geometry (mm): shoulder J2 at height d1 = 352 and a1 = 70 forward of J1; upper arm a2 = 360;
// forearm to the wrist centre d4 = 380; wrist centre to flange d6 = 65. J2, J3 and J5 turn about
// +y of their link, J4 and J6 about the forearm axis, J1 about base +z:
//   T_base_flange = Rz(q1) · T(70,0,352) · Ry(q2) · T(0,0,360) · Ry(q3) · T(380,0,0)
//                   · Rx(q4) · Ry(q5) · Rx(q6) · T(65,0,0) · Ry(90°)
// docs/frames.md has the figure. The derivation of the inverse is in irb140_kinematics.cpp.
//
// Every function here is pure, allocation-free and thread-safe.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>

namespace periscope::robotlink {

using JointsRad = std::array<double, 6>;  // J1..J6 as the IRC5 counts them

struct JointLimits {
  std::array<double, 6> min_rad;
  std::array<double, 6> max_rad;
  std::array<double, 6> max_speed_rad_s;
};

// J1 ±180°, J2 −90/+110°, J3 −230/+50°, J4 ±200°, J5 ±115°, J6 ±400°; speeds from the thesis's
// Table 1: 150, 160, 170, 320, 400, 460 °/s.
const JointLimits& irb140Limits();

// Link lengths in mm (for the simulator and the docs; the solver uses the same numbers).
struct Irb140Geometry {
  static constexpr double kD1_mm = 352.0;  // base to shoulder height
  static constexpr double kA1_mm = 70.0;   // shoulder forward offset
  static constexpr double kA2_mm = 360.0;  // upper arm
  static constexpr double kD4_mm = 380.0;  // forearm, elbow to wrist centre
  static constexpr double kD6_mm = 65.0;   // wrist centre to flange
};

// T_base_flange (tool0), translation in mm.
Eigen::Isometry3d irb140Forward(const JointsRad& q);

// The arm stretched out: the farthest the flange gets from the shoulder (J2 axis), mm.
constexpr double kIrb140ShoulderToFlangeMax_mm =
    Irb140Geometry::kA2_mm + Irb140Geometry::kD4_mm + Irb140Geometry::kD6_mm;
// Whether a flange position could be reached at all: within kIrb140ShoulderToFlangeMax_mm +
// `slack_mm` of the shoulder at the J1 angle that brings it nearest. A necessary condition
// only: orientation and joint limits are not checked (irb140NearestSolution does that).
bool irb140WithinReach(const Eigen::Vector3d& flange_mm, double slack_mm);

// Every analytic branch: 2 shoulder (front/back) × 2 elbow (up/down) × 2 wrist (flip), fewer
// when the wrist centre is out of reach. Each angle is brought into its joint range by ±2π if
// some multiple fits (J4/J6 take the value nearest 0), otherwise left in (−π, π]; branches are
// NOT filtered by the joint limits (use withinLimits). At a wrist singularity (sin θ5 < 1e-10)
// only θ4 ± θ6 is determined: θ4 = 0 is returned and the flipped branch is dropped. With the
// wrist centre on the J1 axis (shoulder singularity) θ1 = 0 and π are returned.
struct IkSolutions {
  std::array<JointsRad, 8> solutions;
  int count = 0;
};
IkSolutions irb140Inverse(const Eigen::Isometry3d& T_base_flange);

bool withinLimits(const JointsRad& q);

// The analytic solution nearest to `current` that lies within the joint limits, trying the ±2π
// variants of every joint; "nearest" is the shortest synchronous move, max_j |Δq_j| / vmax_j,
// ties broken by the sum of squares. At a wrist singularity θ4 stays at current[3]. nullopt if
// no solution is within the limits (or the pose is out of reach).
std::optional<JointsRad> irb140NearestSolution(const Eigen::Isometry3d& T_base_flange,
                                               const JointsRad& current);

// Geometric Jacobian of the flange: rows vx, vy, vz (metres per second per rad/s, so that the
// translation and rotation rows are comparable) then wx, wy, wz; base frame.
using Jacobian6 = Eigen::Matrix<double, 6, 6>;
Jacobian6 irb140Jacobian(const JointsRad& q);

// Singularity measures used by the safety limiter.
struct SingularityMeasure {
  double wrist_margin_rad;  // |θ5| (0 at the wrist singularity)
  double condition_number;  // σmax / σmin of irb140Jacobian (infinity when σmin is 0)
};
SingularityMeasure irb140Singularity(const JointsRad& q);

}  // namespace periscope::robotlink
