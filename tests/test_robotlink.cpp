// tests/test_robotlink.cpp — IRB140 kinematics, pose sources, prediction, mapping, safety limiter.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/pose.h"
#include "robotlink/irb140_kinematics.h"

namespace periscope::robotlink {
namespace {

using core::degToRad;

JointsRad deg(double a, double b, double c, double d, double e, double f) {
  return {degToRad(a), degToRad(b), degToRad(c), degToRad(d), degToRad(e), degToRad(f)};
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.linear() - b.linear()).cwiseAbs().maxCoeff();
}

double jointDistanceMod2Pi(const JointsRad& a, const JointsRad& b) {
  double worst = 0.0;
  for (std::size_t j = 0; j < 6; ++j) {
    worst = std::max(worst, std::abs(std::remainder(a[j] - b[j], 2.0 * core::kPi)));
  }
  return worst;
}

JointsRad randomJoints(std::mt19937_64& rng) {
  const JointLimits& lim = irb140Limits();
  JointsRad q;
  for (std::size_t j = 0; j < 6; ++j) {
    q[j] = std::uniform_real_distribution<double>(lim.min_rad[j], lim.max_rad[j])(rng);
  }
  return q;
}

TEST(Irb140Kinematics, ZeroJointsPutTool0AtTheDataSheetPosition) {
  const Eigen::Isometry3d T = irb140Forward(deg(0, 0, 0, 0, 0, 0));
  EXPECT_NEAR(T.translation().x(), 515.0, 1e-12);  // 70 + 380 + 65
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(T.translation().z(), 712.0, 1e-12);  // 352 + 360
  // RAPID reports tool0 at the calibration position as [0.707107, 0, 0.707107, 0].
  const Eigen::Quaterniond q(T.linear());
  EXPECT_NEAR(std::abs(q.w()), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q.y() * (q.w() > 0 ? 1 : -1), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q.x(), 0.0, 1e-12);
  EXPECT_NEAR(q.z(), 0.0, 1e-12);
}

TEST(Irb140Kinematics, KnownConfigurations) {
  // J1 = 90°: the whole arm turns to base +y.
  Eigen::Vector3d p = irb140Forward(deg(90, 0, 0, 0, 0, 0)).translation();
  EXPECT_NEAR(p.x(), 0.0, 1e-9);
  EXPECT_NEAR(p.y(), 515.0, 1e-9);
  EXPECT_NEAR(p.z(), 712.0, 1e-9);
  // J2 = +90°: upper arm leans forward to horizontal, forearm points straight down.
  p = irb140Forward(deg(0, 90, 0, 0, 0, 0)).translation();
  EXPECT_NEAR(p.x(), 70.0 + 360.0, 1e-9);
  EXPECT_NEAR(p.z(), 352.0 - 380.0 - 65.0, 1e-9);
  // J3 = −90°: forearm points straight up.
  p = irb140Forward(deg(0, 0, -90, 0, 0, 0)).translation();
  EXPECT_NEAR(p.x(), 70.0, 1e-9);
  EXPECT_NEAR(p.z(), 712.0 + 380.0 + 65.0, 1e-9);
  // J5 = +90°: flange points down (positive J5 tilts the flange downwards).
  p = irb140Forward(deg(0, 0, 0, 0, 90, 0)).translation();
  EXPECT_NEAR(p.x(), 450.0, 1e-9);
  EXPECT_NEAR(p.z(), 712.0 - 65.0, 1e-9);
}

TEST(Irb140Kinematics, ThesisHomeIsWithinLimitsAndNearItsReportedTcp) {
  const JointsRad home = deg(0, 0, 0, 0, -80, -180);
  EXPECT_TRUE(withinLimits(home));  // J6 = −180° is inside ±400°
  const Eigen::Vector3d p = irb140Forward(home).translation();
  EXPECT_NEAR(p.x(), 450.0 + 65.0 * std::cos(degToRad(80)), 1e-9);
  EXPECT_NEAR(p.z(), 712.0 + 65.0 * std::sin(degToRad(80)), 1e-9);
  // The thesis read (460.27, 0, 768.52) off RobotStudio; our tool0 at the same joints is
  // (461.29, 0, 776.01). The 7.6 mm gap is along the flange axis (as if the flange were 57.5 mm
  // from the wrist centre); we keep the data-sheet 65 mm and note the difference.
  EXPECT_NEAR(p.x(), 460.27, 1.5);
  EXPECT_NEAR(p.y(), 0.0, 1e-9);
  EXPECT_NEAR(p.z(), 768.52, 8.0);
}

TEST(Irb140Kinematics, LimitsMatchTheDataSheet) {
  const JointLimits& lim = irb140Limits();
  EXPECT_DOUBLE_EQ(lim.min_rad[2], degToRad(-230));
  EXPECT_DOUBLE_EQ(lim.max_rad[2], degToRad(50));
  EXPECT_DOUBLE_EQ(lim.max_rad[5], degToRad(400));
  EXPECT_DOUBLE_EQ(lim.max_speed_rad_s[0], degToRad(150));
  EXPECT_DOUBLE_EQ(lim.max_speed_rad_s[5], degToRad(460));
  EXPECT_TRUE(withinLimits(deg(180, 110, 50, 200, 115, 400)));
  EXPECT_FALSE(withinLimits(deg(0, 111, 0, 0, 0, 0)));
  EXPECT_FALSE(withinLimits(deg(0, 0, 51, 0, 0, 0)));
  EXPECT_FALSE(withinLimits(deg(0, 0, -231, 0, 0, 0)));
  EXPECT_FALSE(withinLimits(deg(0, 0, 0, 0, -116, 0)));
  EXPECT_FALSE(withinLimits({std::nan(""), 0, 0, 0, 0, 0}));
}

// The acceptance test: ≥ 100 000 random reachable poses; every returned branch
// reproduces the pose, and one branch is the configuration that generated it.
TEST(Irb140Kinematics, RoundTripOnRandomReachablePoses) {
  std::mt19937_64 rng(20261212);
  constexpr int kPoses = 100000;
  int generator_found = 0, generator_checked = 0;
  double worst_pos_mm = 0.0, worst_rot = 0.0;
  for (int n = 0; n < kPoses; ++n) {
    const JointsRad q = randomJoints(rng);
    const Eigen::Isometry3d T = irb140Forward(q);
    const IkSolutions ik = irb140Inverse(T);
    ASSERT_GE(ik.count, 1) << "pose " << n;
    bool found = false;
    for (int i = 0; i < ik.count; ++i) {
      const JointsRad& s = ik.solutions[static_cast<std::size_t>(i)];
      const Eigen::Isometry3d Ts = irb140Forward(s);
      worst_pos_mm = std::max(worst_pos_mm, (Ts.translation() - T.translation()).norm());
      worst_rot = std::max(worst_rot, rotationError(Ts, T));
      if (jointDistanceMod2Pi(s, q) < 1e-7) found = true;
    }
    // Near the wrist singularity only θ4 + θ6 is defined, so the generator can't be recovered.
    if (std::abs(std::sin(q[4])) > 1e-3) {
      ++generator_checked;
      if (found) ++generator_found;
    }
  }
  EXPECT_LT(worst_pos_mm, 1e-9);
  EXPECT_LT(worst_rot, 1e-9);
  EXPECT_EQ(generator_found, generator_checked);
  EXPECT_GT(generator_checked, kPoses * 99 / 100);
}

TEST(Irb140Kinematics, PoseNearTheBaseAxisHasEightBranches) {
  // Wrist centre at about (13, 2, 1064) mm: reachable over the front and over the back.
  const IkSolutions ik = irb140Inverse(irb140Forward(deg(10, -20, -60, 40, 50, 60)));
  EXPECT_EQ(ik.count, 8);
}

TEST(Irb140Kinematics, NearestSolutionReturnsTheCurrentConfiguration) {
  std::mt19937_64 rng(7);
  for (int n = 0; n < 20000; ++n) {
    const JointsRad q = randomJoints(rng);
    if (std::abs(std::sin(q[4])) < 1e-3) continue;
    const auto nearest = irb140NearestSolution(irb140Forward(q), q);
    ASSERT_TRUE(nearest.has_value()) << n;
    ASSERT_TRUE(withinLimits(*nearest));
    for (std::size_t j = 0; j < 6; ++j) ASSERT_NEAR((*nearest)[j], q[j], 1e-7) << n << " J" << j;
  }
}

TEST(Irb140Kinematics, NearestSolutionUsesTwoPiVariantsOfTheWristJoints) {
  // J6 at +350°: the analytic branch gives −10°, the nearest in-limit variant is +350°.
  const JointsRad q = deg(0, 10, 10, 190, 30, 350);
  const auto nearest = irb140NearestSolution(irb140Forward(q), q);
  ASSERT_TRUE(nearest.has_value());
  EXPECT_NEAR((*nearest)[3], degToRad(190), 1e-9);
  EXPECT_NEAR((*nearest)[5], degToRad(350), 1e-9);
  // From a current J6 of −370° the same pose is reached at J6 = −370°.
  JointsRad current = q;
  current[5] = degToRad(-370);
  const auto other = irb140NearestSolution(irb140Forward(q), current);
  ASSERT_TRUE(other.has_value());
  EXPECT_NEAR((*other)[5], degToRad(-370), 1e-9);
}

TEST(Irb140Kinematics, WristSingularityKeepsJ4) {
  const JointsRad q = deg(0, 0, 0, 30, 0, 40);  // θ5 = 0: only θ4 + θ6 = 70° matters
  JointsRad current = q;
  current[3] = degToRad(25);
  const auto nearest = irb140NearestSolution(irb140Forward(q), current);
  ASSERT_TRUE(nearest.has_value());
  EXPECT_NEAR((*nearest)[3], degToRad(25), 1e-9);
  EXPECT_NEAR((*nearest)[5], degToRad(45), 1e-9);
  const Eigen::Isometry3d Ts = irb140Forward(*nearest);
  EXPECT_LT((Ts.translation() - irb140Forward(q).translation()).norm(), 1e-9);
  EXPECT_LT(rotationError(Ts, irb140Forward(q)), 1e-12);
}

TEST(Irb140Kinematics, UnreachablePosesHaveNoSolution) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(1500, 0, 500);
  EXPECT_EQ(irb140Inverse(far).count, 0);
  EXPECT_FALSE(irb140NearestSolution(far, deg(0, 0, 0, 0, 0, 0)).has_value());
  // Below the floor under the base: the analytic chain reaches it with the upper arm pointing
  // down, which J2's −90/+110° forbids.
  Eigen::Isometry3d below = Eigen::Isometry3d::Identity();
  below.linear() = Eigen::AngleAxisd(core::kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  below.translation() = Eigen::Vector3d(0, 0, -265);
  const IkSolutions ik = irb140Inverse(below);
  EXPECT_GT(ik.count, 0);
  for (int i = 0; i < ik.count; ++i) EXPECT_FALSE(withinLimits(ik.solutions[i]));
  EXPECT_FALSE(irb140NearestSolution(below, deg(0, 0, 0, 0, 0, 0)).has_value());
}

TEST(Irb140Kinematics, JacobianMatchesFiniteDifferences) {
  const JointsRad q = deg(15, 25, -35, 45, 55, 65);
  const Jacobian6 J = irb140Jacobian(q);
  const Eigen::Isometry3d T0 = irb140Forward(q);
  constexpr double h = 1e-7;
  for (std::size_t j = 0; j < 6; ++j) {
    JointsRad qh = q;
    qh[j] += h;
    const Eigen::Isometry3d T1 = irb140Forward(qh);
    const Eigen::Vector3d dp_m = (T1.translation() - T0.translation()) * 1e-3 / h;
    const Eigen::AngleAxisd dr(T1.linear() * T0.linear().transpose());
    const Eigen::Vector3d w = dr.axis() * dr.angle() / h;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(J(r, static_cast<int>(j)), dp_m(r), 1e-6) << "J" << j;
      EXPECT_NEAR(J(3 + r, static_cast<int>(j)), w(r), 1e-6) << "J" << j;
    }
  }
}

TEST(Irb140Kinematics, ConditionNumberGrowsTowardsTheWristSingularity) {
  const SingularityMeasure home = irb140Singularity(deg(0, 0, 0, 0, -80, -180));
  const SingularityMeasure near = irb140Singularity(deg(0, 0, 0, 0, -2, -180));
  const SingularityMeasure at = irb140Singularity(deg(0, 0, 0, 0, 0, -180));
  EXPECT_NEAR(home.wrist_margin_rad, degToRad(80), 1e-12);
  EXPECT_LT(home.condition_number, near.condition_number);
  EXPECT_GT(at.condition_number, 1e6);
  EXPECT_LT(home.condition_number, 30.0);
}

}  // namespace
}  // namespace periscope::robotlink
