// tests/camera_pose_test_support.h — a camera tool pose the simulated cell's tests film from.
#pragma once

#include <Eigen/Geometry>

namespace periscope::test {

// The camera tool 700 mm up and 300 mm out along base +x, looking along base +x at the cell
// (docs/frames.md: the tool looks along its -z).
inline Eigen::Isometry3d toolLookingAlongBaseX() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, 1);
  R.col(2) = Eigen::Vector3d(-1, 0, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(300, 0, 700);
  return T;
}

}  // namespace periscope::test
