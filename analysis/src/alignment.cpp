// analysis/src/alignment.cpp — fixed frame rotation and constant-offset fit.
#include "analysis/alignment.h"

#include <cassert>

namespace periscope::analysis {

std::vector<core::Pose> rotateIntoFrame(std::span<const core::Pose> poses,
                                        const Eigen::Quaterniond& R_ref_follower) {
  const Eigen::Quaterniond R = R_ref_follower.normalized();
  std::vector<core::Pose> out;
  out.reserve(poses.size());
  for (const core::Pose& p : poses) {
    core::Pose q = p;
    q.position_mm = R * p.position_mm;
    q.orientation = (R * p.orientation * R.conjugate()).normalized();
    out.push_back(q);
  }
  return out;
}

std::vector<core::Pose> rotateWorld(std::span<const core::Pose> poses,
                                    const Eigen::Quaterniond& W) {
  const Eigen::Quaterniond R = W.normalized();
  std::vector<core::Pose> out(poses.begin(), poses.end());
  for (core::Pose& p : out) {
    p.position_mm = R * p.position_mm;
    p.orientation = (R * p.orientation).normalized();
  }
  return out;
}

AxisOffsets fitConstantOffset(const PoseTrace& reference, const PoseTrace& follower) {
  assert(reference.size() == follower.size() && "fitConstantOffset: resample the follower first");
  AxisOffsets offsets{};
  const std::size_t n = reference.size();
  if (n == 0) return offsets;
  for (std::size_t a = 0; a < kAxisCount; ++a) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += reference.axis[a][i] - follower.axis[a][i];
    offsets[a] = sum / static_cast<double>(n);
  }
  return offsets;
}

PoseTrace applyOffset(PoseTrace trace, const AxisOffsets& offsets) {
  for (std::size_t a = 0; a < kAxisCount; ++a)
    for (double& v : trace.axis[a]) v += offsets[a];
  return trace;
}

Eigen::Quaterniond fitOrientationOffset(std::span<const core::Pose> reference,
                                        std::span<const core::Pose> follower) {
  assert(reference.size() == follower.size() && "fitOrientationOffset: pair the poses first");
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (std::size_t i = 0; i < reference.size(); ++i) {
    const Eigen::Quaterniond d = reference[i].orientation.conjugate() * follower[i].orientation;
    Eigen::Vector4d v(d.w(), d.x(), d.y(), d.z());
    if (i > 0 && v.dot(sum) < 0.0) v = -v;  // q and −q are the same rotation
    sum += v;
  }
  if (sum.norm() < 1e-12) return Eigen::Quaterniond::Identity();
  sum.normalize();
  return Eigen::Quaterniond(sum[0], sum[1], sum[2], sum[3]);
}

std::vector<core::Pose> removeOrientationOffset(std::span<const core::Pose> poses,
                                                const Eigen::Quaterniond& K) {
  std::vector<core::Pose> out(poses.begin(), poses.end());
  const Eigen::Quaterniond K_inv = K.conjugate();
  for (core::Pose& p : out) p.orientation = (p.orientation * K_inv).normalized();
  return out;
}

}  // namespace periscope::analysis
