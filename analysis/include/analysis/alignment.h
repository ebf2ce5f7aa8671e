// analysis/alignment.h — bringing the follower's log into the reference's frame (eq. 17–19).
//
// The thesis aligned the robot's curves with the Oculus's by a sign/axis swap and constant
// start offsets (Rx* = −Rx + ROy + OOx, ...). Generalised here as a fixed rotation R_ref_follower
// (a parameter: the documented head→robot mapping lives with the robot link, not here) applied
// to positions and orientations, then, when fitting, a constant orientation offset K (below),
// then a constant per-axis offset that is either given or fitted by least squares (the mean
// difference on the common time base).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>
#include <vector>

#include "analysis/trace.h"
#include "core/pose.h"

namespace periscope::analysis {

// p_ref = R_ref_follower * p; q_ref = R_ref_follower * q * R_ref_follower⁻¹ (a change of basis).
std::vector<core::Pose> rotateIntoFrame(std::span<const core::Pose> poses,
                                        const Eigen::Quaterniond& R_ref_follower);

// p' = W * p; q' = W * q: the same poses seen from a turned world (the bodies keep their axes).
// Used to express base-frame camera poses in the HMD's axes (W = R_base_hmd⁻¹) for the angles.
std::vector<core::Pose> rotateWorld(std::span<const core::Pose> poses, const Eigen::Quaterniond& W);

// Added to each follower axis: x, y, z in mm, roll, pitch, yaw in degrees.
using AxisOffsets = std::array<double, kAxisCount>;

// The constant offsets minimising Σ(reference − (follower + offset))² per axis: the mean
// difference. Both traces must share time stamps (resample the follower first).
AxisOffsets fitConstantOffset(const PoseTrace& reference, const PoseTrace& follower);

PoseTrace applyOffset(PoseTrace trace, const AxisOffsets& offsets);

// The constant rotation K with follower ≈ reference · K — a camera mounted at a fixed angle to
// the head's axes, which per-axis Euler offsets cannot undo: the sign-aligned, normalised mean
// of reference⁻¹ · follower over poses paired by index (same times).
Eigen::Quaterniond fitOrientationOffset(std::span<const core::Pose> reference,
                                        std::span<const core::Pose> follower);

// q · K⁻¹ for every pose.
std::vector<core::Pose> removeOrientationOffset(std::span<const core::Pose> poses,
                                                const Eigen::Quaterniond& K);

}  // namespace periscope::analysis
