// tests/test_robotlink.cpp — IRB140 kinematics, pose sources, prediction, mapping, safety limiter.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <thread>

#include "core/clock.h"
#include "core/pose.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/safety_limiter.h"
#include "robotlink/telemetry_records.h"
#include "teleop/head_mapping.h"
#include "tracking/pose_log.h"
#include "tracking/pose_predictor.h"
#include "tracking/pose_source.h"
#include "tracking/synthetic_head_motion.h"

namespace periscope::robotlink {
using namespace periscope::teleop;    // the mapping
using namespace periscope::tracking;  // the head pose it is fed
namespace {

using core::degToRad;
using core::radToDeg;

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

// Exact singular configurations, which random sampling never hits: every branch must still
// reproduce the pose.
TEST(Irb140Kinematics, SingularConfigurationsRoundTrip) {
  const double q3_on_axis = -(core::kPi / 2 + std::asin(70.0 / 380.0));  // wrist centre on J1
  const JointsRad cases[] = {
      deg(0, 0, 0, 30, 0, 40),                // wrist: J5 = 0
      deg(20, 10, -20, 30, 180, 40),          // J5 = 180° (outside the limits)
      {0.3, 0.0, q3_on_axis, 0.2, 0.5, 0.1},  // shoulder: wrist centre on J1
      deg(0, 0, -90, 0, 30, 0),               // arm stretched straight up (s3 = −1)
      deg(0, 0, 90, 0, 30, 0),                // forearm folded back (s3 = 1)
  };
  for (const JointsRad& q : cases) {
    const Eigen::Isometry3d T = irb140Forward(q);
    const IkSolutions ik = irb140Inverse(T);
    ASSERT_GE(ik.count, 1);
    for (int i = 0; i < ik.count; ++i) {
      const Eigen::Isometry3d Ts = irb140Forward(ik.solutions[static_cast<std::size_t>(i)]);
      EXPECT_LT((Ts.translation() - T.translation()).norm(), 1e-6) << i;
      EXPECT_LT(rotationError(Ts, T), 1e-6) << i;
    }
  }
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

// Every pose the arm takes, over joints drawn anywhere in their ranges, is within reach with no
// slack; the stretched-out arm is at its edge; and a point a little beyond is not.
TEST(Irb140Kinematics, ReachBoundHoldsEveryForwardPoseAndRefusesBeyondIt) {
  std::mt19937 rng(23);
  const JointLimits& lim = irb140Limits();
  for (int i = 0; i < 20000; ++i) {
    JointsRad q{};
    for (std::size_t j = 0; j < 6; ++j)
      q[j] = std::uniform_real_distribution<double>(lim.min_rad[j], lim.max_rad[j])(rng);
    const Eigen::Vector3d p = irb140Forward(q).translation();
    ASSERT_TRUE(irb140WithinReach(p, 1e-6)) << p.transpose();
  }
  // J2 = 0, J3 = -90 deg: the forearm straight up from the shoulder, the wrist straight on.
  const Eigen::Vector3d up = irb140Forward(deg(0, 0, -90, 0, 0, 0)).translation();
  EXPECT_NEAR(up.z() - Irb140Geometry::kD1_mm, kIrb140ShoulderToFlangeMax_mm, 1e-6)
      << up.transpose();
  EXPECT_TRUE(irb140WithinReach(up, 1e-6));
  EXPECT_FALSE(irb140WithinReach(up + Eigen::Vector3d(0, 0, 2.0), 1.0));
  EXPECT_FALSE(irb140WithinReach(Eigen::Vector3d(1500, 0, 500), 1.0));
  EXPECT_FALSE(irb140WithinReach(Eigen::Vector3d(-1000, 0, 352), 1.0)) << "behind the base";
  EXPECT_FALSE(irb140WithinReach(Eigen::Vector3d(NAN, 0, 500), 1.0));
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

// ---------------------------------------------------------------- pose logs

Eigen::Quaterniond yawQ(double deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(degToRad(deg), Eigen::Vector3d::UnitY()));
}

TEST(PoseLog, ReadsPeriscopeCsvByColumnName) {
  const auto log = parsePoseLog(
      "extra,qw,qx,qy,qz,time_ns,x_mm,y_mm,z_mm\n"
      "7,1,0,0,0,1000,1,2,3\n"
      "7,0,0,2,0,2000,4,5,6\n",
      "test.csv");
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_EQ(log->samples.size(), 2u);
  EXPECT_EQ(log->samples[1].time_ns, 2000);
  EXPECT_DOUBLE_EQ(log->samples[1].position_mm.z(), 6.0);
  EXPECT_NEAR(log->samples[1].orientation.y(), 1.0, 1e-12);  // normalised
}

TEST(PoseLog, ReadsTheThesisFormatWithUnderscoresAndSpaces) {
  const auto log = parsePoseLog(
      "0.000_-30.004_-13.2617_-472.657_1_0_0_0\n"
      "0.010 -30.5 -13.0 -472.0  0.9999 0.01 0 0\n",
      "thesis.txt");
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_EQ(log->samples.size(), 2u);
  EXPECT_EQ(log->samples[1].time_ns, 10'000'000);  // seconds → ns
  EXPECT_DOUBLE_EQ(log->samples[0].position_mm.x(), -30.004);
  EXPECT_DOUBLE_EQ(log->samples[0].orientation.w(), 1.0);
}

TEST(PoseLog, EachBadInputHasItsOwnError) {
  auto err = [](std::string_view text) {
    auto r = parsePoseLog(text, "f.csv");
    return r.ok() ? std::string("ok") : r.error().message;
  };
  EXPECT_EQ(err(""), "f.csv: no pose samples");
  EXPECT_EQ(err("time_ns,x_mm,y_mm,z_mm,qw,qx,qy\n"), "f.csv line 1: header has no column 'qz'");
  EXPECT_EQ(err("time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n1,0,0,0,1,0,0\n"),
            "f.csv line 2: expected 8 fields, found 7");
  EXPECT_EQ(err("time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n1,0,abc,0,1,0,0,0\n"),
            "f.csv line 2: field 3 ('abc') is not a finite number");
  EXPECT_EQ(err("time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n5,0,0,0,1,0,0,0\n5,0,0,0,1,0,0,0\n"),
            "f.csv line 3: time does not increase");
  EXPECT_NE(err("0 0 0 0 0 0 0 0\n").find("f.csv line 1: "), std::string::npos);  // zero quat
  EXPECT_EQ(err("time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n"), "f.csv: no pose samples");
}

TEST(PoseLog, SamplesInterpolateLinearlyAndSlerp) {
  PoseLog log;
  core::Pose a, b;
  a.time_ns = 0;
  b.time_ns = 100;
  b.position_mm = Eigen::Vector3d(10, 20, 30);
  b.orientation = yawQ(90);
  log.samples = {a, b};
  const core::Pose mid = samplePoseLog(log, 25);
  EXPECT_NEAR(mid.position_mm.x(), 2.5, 1e-12);
  EXPECT_NEAR(mid.position_mm.z(), 7.5, 1e-12);
  EXPECT_NEAR(radToDeg(core::angularDistanceRad(mid.orientation, a.orientation)), 22.5, 1e-9);
  EXPECT_EQ(mid.time_ns, 25);
  EXPECT_EQ(samplePoseLog(log, -5).position_mm, a.position_mm);
  EXPECT_EQ(samplePoseLog(log, 500).position_mm, b.position_mm);
}

TEST(PoseLog, RowsRoundTrip) {
  core::Pose p;
  p.time_ns = 123456789;
  p.position_mm = Eigen::Vector3d(1.5, -2.25, 3.125);
  p.orientation = yawQ(33);
  const auto log = parsePoseLog(poseLogHeader() + poseLogRow(p), "rt");
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->samples[0].time_ns, p.time_ns);
  EXPECT_NEAR((log->samples[0].position_mm - p.position_mm).norm(), 0.0, 1e-6);
  EXPECT_LT(core::angularDistanceRad(log->samples[0].orientation, p.orientation), 1e-8);
}

TEST(LogPoseSource, SteppedReplayAdvancesAndHoldsTheLastSampleAtTheEnd) {
  PoseLog log;
  for (int i = 0; i < 3; ++i) {
    core::Pose p;
    p.time_ns = 5'000'000'000 + i * 20'000'000;  // 20 ms apart, on the log's own time base
    p.position_mm.x() = i * 10.0;
    log.samples.push_back(p);
  }
  auto src = makeLogPoseSource(log, ReplayMode::kStepped, 10'000'000, false, "mem");
  const auto first = src->latest();
  ASSERT_TRUE(first);
  double x_prev = first->position_mm.x();
  core::TimestampNs t_prev = first->time_ns;
  EXPECT_NEAR(x_prev, 0.0, 1e-12);
  for (int k = 1; k <= 4; ++k) {
    const auto s = src->latest();
    EXPECT_EQ(s->time_ns - t_prev, 10'000'000);
    EXPECT_NEAR(s->position_mm.x(), k * 5.0, 1e-9);  // halfway between keys on odd steps
    t_prev = s->time_ns;
  }
  const auto end1 = src->latest();
  const auto end2 = src->latest();
  EXPECT_EQ(end1->time_ns, end2->time_ns);  // nothing newer: same time, so it ages
  EXPECT_NEAR(end2->position_mm.x(), 20.0, 1e-12);
}

TEST(LogPoseSource, OpensAFileThroughTheFactory) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("periscope_test_poselog_" + std::to_string(::getpid()) + ".txt");
  { std::ofstream(file) << "0_0_0_0_1_0_0_0\n1_100_0_0_1_0_0_0\n"; }
  PoseConfig c;
  c.source = PoseSourceKind::kLog;
  c.log_file = file.string();
  auto src = openPoseSource(c);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const auto p = (*src)->latest();
  ASSERT_TRUE(p);
  EXPECT_LT(std::abs(p->time_ns - core::Clock::nowNs()), 1'000'000'000);
  std::filesystem::remove(file);
  c.log_file = file.string();
  EXPECT_EQ(openPoseSource(c).error().message, "cannot open pose log " + file.string());
}

// ---------------------------------------------------------------- synthetic motion

double maxSpeedDegS(const SyntheticHeadMotion& m, double seconds, bool fast_only) {
  double worst = 0.0;
  constexpr core::DurationNs kDt = 1'000'000;
  for (core::DurationNs t = 0; t < core::sToNs(seconds); t += kDt) {
    if (fast_only && !m.inFastSegment(t)) continue;
    const double a = core::angularDistanceRad(m.truth(t).orientation, m.truth(t + kDt).orientation);
    worst = std::max(worst, radToDeg(a) / core::nsToS(kDt));
  }
  return worst;
}

TEST(SyntheticHeadMotion, IsRepeatableAndSeeded) {
  const SyntheticHeadMotion a({.seed = 5}), b({.seed = 5}), c({.seed = 6});
  for (core::DurationNs t : {0LL, 1'234'567'890LL, 30'000'000'000LL}) {
    EXPECT_EQ(a.truth(t).orientation.coeffs(), b.truth(t).orientation.coeffs());
    EXPECT_EQ(a.truth(t).position_mm, b.truth(t).position_mm);
  }
  EXPECT_GT(core::angularDistanceRad(a.truth(core::sToNs(2)).orientation,
                                     c.truth(core::sToNs(2)).orientation),
            1e-3);
}

TEST(SyntheticHeadMotion, FastSegmentsReachTheirPeakSpeedNaturalMotionStaysSlow) {
  const SyntheticHeadMotion natural({.seed = 3, .fast_segments = false});
  const double slow = maxSpeedDegS(natural, 60, false);
  EXPECT_GT(slow, 20.0);
  EXPECT_LT(slow, 120.0);
  const SyntheticHeadMotion fast({.seed = 3, .fast_segments = true, .peak_speed_deg_s = 600});
  const double quick = maxSpeedDegS(fast, 60, true);
  EXPECT_GT(quick, 450.0);
  EXPECT_LT(quick, 600.0 + slow);
}

TEST(SyntheticHeadMotion, DropoutsOnlyWhenAskedAndOfBoundedLength) {
  const SyntheticHeadMotion off({.seed = 9, .dropouts = false});
  const SyntheticHeadMotion on({.seed = 9, .dropouts = true});
  int lost_off = 0, runs = 0;
  core::DurationNs run = 0, longest = 0;
  constexpr core::DurationNs kDt = 1'000'000;
  for (core::DurationNs t = 0; t < core::sToNs(120); t += kDt) {
    if (!off.tracking(t)) ++lost_off;
    if (!on.tracking(t)) {
      if (run == 0) ++runs;
      run += kDt;
      longest = std::max(longest, run);
    } else {
      run = 0;
    }
  }
  EXPECT_EQ(lost_off, 0);
  EXPECT_GE(runs, 3);
  EXPECT_LE(longest, 401 * kDt);
}

TEST(SyntheticPoseSource, DeliversNewestSamplesOnTheClock) {
  auto src = makeSyntheticPoseSource({.seed = 2}, 500.0);
  core::TimestampNs prev = 0;
  for (int i = 0; i < 5; ++i) {
    const core::TimestampNs before = core::Clock::nowNs();
    const auto p = src->latest();
    ASSERT_TRUE(p);
    EXPECT_GE(p->time_ns, prev);
    EXPECT_LE(p->time_ns, core::Clock::nowNs());
    EXPECT_GT(p->time_ns, before - 2'000'000 - 1);  // at most one 2 ms sample period old
    prev = p->time_ns;
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
}

// ---------------------------------------------------------------- OpenHMD
#if PERISCOPE_WITH_OPENHMD  // without it: tests/test_build_features.cpp

TEST(OpenHmdPoseSource, NullDeviceGivesIdentityOnTheClock) {
  auto src = openOpenHmdPoseSource(0, "HMD Null Device");
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->describe(), "openhmd: HMD Null Device");
  const core::TimestampNs before = core::Clock::nowNs();
  const auto p = (*src)->latest();
  ASSERT_TRUE(p);
  EXPECT_GE(p->time_ns, before);
  EXPECT_LT(core::angularDistanceRad(p->orientation, Eigen::Quaterniond::Identity()), 1e-6);
  const auto q = (*src)->latest();
  EXPECT_GT(q->time_ns, p->time_ns);
}

TEST(OpenHmdPoseSource, UnknownDeviceNamesWhatExists) {
  auto src = openOpenHmdPoseSource(0, "No Such Headset");
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("no device 'No Such Headset'"), std::string::npos);
  EXPECT_NE(src.error().message.find("HMD Null Device"), std::string::npos);
  EXPECT_FALSE(openOpenHmdPoseSource(63, "").ok());
}

// Without a headset OpenHMD still lists its External Device and HMD Null Device; the automatic
// pick takes neither, says so with the list, and falls back only where that was allowed.
TEST(OpenHmdPoseSource, AutomaticPickSkipsNullAndExternalDevices) {
  auto src = openOpenHmdPoseSource(-1, "");
  if (src.ok()) GTEST_SKIP() << "a real headset is connected: " << (*src)->describe();
  EXPECT_NE(src.error().message.find("no headset"), std::string::npos) << src.error().message;
  EXPECT_NE(src.error().message.find("HMD Null Device (HMD, null)"), std::string::npos)
      << src.error().message;
  EXPECT_NE(src.error().message.find("External"), std::string::npos) << src.error().message;

  PoseConfig c;
  c.source = PoseSourceKind::kOpenHmd;
  std::string reason;
  auto fallback = openPoseSource(c, &reason);
  ASSERT_TRUE(fallback.ok()) << fallback.error().message;
  EXPECT_EQ((*fallback)->describe().rfind("synthetic", 0), 0u) << (*fallback)->describe();
  EXPECT_NE(reason.find("no headset"), std::string::npos) << reason;
  EXPECT_NE(reason.find("synthetic head instead"), std::string::npos) << reason;

  c.openhmd_fallback = false;  // what `periscope run --pose openhmd` asks for
  auto strict = openPoseSource(c);
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.error().message.find("HMD Null Device"), std::string::npos);
  // Named explicitly, the Null device still opens (the tests' stand-in for a headset).
  c.openhmd_device_name = "HMD Null Device";
  EXPECT_TRUE(openPoseSource(c).ok());
}
#endif

// ---------------------------------------------------------------- prediction

TEST(PosePredictor, ConstantAngularVelocityIsPredictedExactly) {
  PosePredictor pred({.horizon_ms = 40,
                      .use_acceleration = false,
                      .smoothing_ms = 8,
                      .model = PredictionModel::kConstantVelocity});
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, -0.2).normalized();
  const double w = degToRad(200);
  for (int i = 0; i <= 200; ++i) {
    core::Pose p;
    p.time_ns = i * 2'000'000;
    p.orientation = Eigen::AngleAxisd(w * core::nsToS(p.time_ns), axis);
    p.position_mm = Eigen::Vector3d(0.5, 0, -0.25) * core::nsToMs(p.time_ns);
    ASSERT_TRUE(pred.addSample(p));
  }
  const auto out = pred.predict();
  ASSERT_TRUE(out);
  EXPECT_EQ(out->time_ns, 400'000'000 + 40'000'000);
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(w * 0.44, axis));
  EXPECT_LT(core::angularDistanceRad(out->orientation, truth), 1e-9);
  EXPECT_NEAR(out->position_mm.x(), 0.5 * 440, 1e-6);
  EXPECT_NEAR((pred.angularVelocityRadS() - w * axis).norm(), 0.0, 1e-9);
}

TEST(PosePredictor, AccelerationModelHelpsUnderConstantAcceleration) {
  auto run = [](bool accel) {
    PosePredictor pred({.horizon_ms = 40,
                        .use_acceleration = accel,
                        .smoothing_ms = 4,
                        .model = PredictionModel::kConstantVelocity});
    const double a = degToRad(1000);  // rad/s²
    for (int i = 0; i <= 100; ++i) {
      core::Pose p;
      p.time_ns = i * 2'000'000;
      const double t = core::nsToS(p.time_ns);
      p.orientation = Eigen::AngleAxisd(0.5 * a * t * t, Eigen::Vector3d::UnitY());
      pred.addSample(p);
    }
    const double t = 0.24;
    const Eigen::Quaterniond truth(Eigen::AngleAxisd(0.5 * a * t * t, Eigen::Vector3d::UnitY()));
    return core::angularDistanceRad(pred.predict()->orientation, truth);
  };
  EXPECT_LT(run(true), 0.5 * run(false));
}

TEST(PosePredictor, IgnoresRepeatsAndNeedsASample) {
  PosePredictor pred({});
  EXPECT_FALSE(pred.predict().has_value());
  core::Pose p;
  p.time_ns = 10;
  EXPECT_TRUE(pred.addSample(p));
  EXPECT_FALSE(pred.addSample(p));
  p.time_ns = 5;
  EXPECT_FALSE(pred.addSample(p));
  EXPECT_EQ(pred.predict()->time_ns, 10 + pred.horizonNs());
}

// ---------------------------------------------------------------- mapping

TEST(HeadToRobotMapping, RecentredHeadMapsToTheHomeCameraPose) {
  auto m = HeadToRobotMapping::create({});
  ASSERT_TRUE(m.ok()) << m.error().message;
  core::Pose head;
  head.position_mm = Eigen::Vector3d(-30.004, -13.2617, -472.657);  // thesis's start offset
  head.orientation = yawQ(17);
  const core::Pose cam = m->map(head);
  EXPECT_LT((cam.position_mm - m->T_base_camera_home().translation()).norm(), 1e-9);
  EXPECT_LT(core::angularDistanceRad(cam.orientation,
                                     Eigen::Quaterniond(m->T_base_camera_home().linear())),
            1e-9);
  // Default tool frame: at home the camera looks forward (+x) and 10° down, right = −y.
  const Eigen::Matrix3d R = m->T_base_camera_home().linear();
  const Eigen::Vector3d view = -R.col(2);
  EXPECT_NEAR(view.x(), std::cos(degToRad(10)), 1e-9);
  EXPECT_NEAR(view.z(), -std::sin(degToRad(10)), 1e-9);
  EXPECT_NEAR(R.col(0).y(), -1.0, 1e-9);
}

TEST(HeadToRobotMapping, AxesFollowTheFramesTable) {
  MappingConfig c;
  c.translation_scale = 0.5;
  auto m = HeadToRobotMapping::create(c);
  ASSERT_TRUE(m.ok());
  core::Pose ref;
  m->recentre(ref);
  const Eigen::Vector3d home = m->T_base_camera_home().translation();
  auto moved = [&](double x, double y, double z) -> Eigen::Vector3d {
    core::Pose h;
    h.position_mm = Eigen::Vector3d(x, y, z);
    const Eigen::Vector3d p = m->map(h).position_mm;
    return p - home;
  };
  EXPECT_LT((moved(100, 0, 0) - Eigen::Vector3d(0, -50, 0)).norm(), 1e-9);  // right
  EXPECT_LT((moved(0, 100, 0) - Eigen::Vector3d(0, 0, 50)).norm(), 1e-9);   // up
  EXPECT_LT((moved(0, 0, -100) - Eigen::Vector3d(50, 0, 0)).norm(), 1e-9);  // forward
  // Turning the head left by 30° (about HMD +y) turns the camera about base +z by 30°, about
  // its own optical centre.
  core::Pose h;
  h.orientation = yawQ(30);
  const core::Pose cam = m->map(h);
  EXPECT_LT((cam.position_mm - home).norm(), 1e-9);
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(degToRad(30), Eigen::Vector3d::UnitZ()) * m->T_base_camera_home().linear();
  EXPECT_LT((cam.orientation.toRotationMatrix() - expected).norm(), 1e-9);
  EXPECT_GT((-cam.orientation.toRotationMatrix().col(2)).y(), 0.4);  // now looks to the left
}

TEST(HeadToRobotMapping, RejectsHomeJointsOutsideTheLimits) {
  MappingConfig c;
  c.home_joints_deg[1] = 120;
  EXPECT_EQ(HeadToRobotMapping::create(c).error().message,
            "mapping.home_joints_deg is outside the IRB140's joint limits");
}

// ---------------------------------------------------------------- safety limiter

struct Rig {
  MappingConfig mapping_config;
  SafetyConfig safety_config;
  HeadToRobotMapping mapping = HeadToRobotMapping::create(mapping_config).value();
  SafetyLimiter limiter =
      SafetyLimiter::create(safety_config, mapping.T_flange_camera(), mapping.homeJoints()).value();
};

// create() and validate(SafetyConfig) apply one set of rules in the same words.
std::string validateText(const SafetyConfig& c) {
  core::ConfigErrors errors;
  validate(c, errors);
  std::string why;
  for (const std::string& line : errors.lines()) why += (why.empty() ? "" : "; ") + line;
  return why;
}

TEST(SafetyLimiter, EachBadSetupHasItsOwnError) {
  const HeadToRobotMapping m = HeadToRobotMapping::create({}).value();
  SafetyConfig c;
  c.workspace_min_mm[1] = 500;
  EXPECT_EQ(
      SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints()).error().message,
      "safety.workspace_min_mm: must be below safety.workspace_max_mm on y ([150, 500, 250] vs "
      "[700, 450, 1000])");
  EXPECT_EQ(SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints()).error().message,
            validateText(c));
  c.workspace_min_mm[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints())) << "a NaN corner";
  c = {};
  c.singularity_slowdown_condition = 90;
  EXPECT_EQ(SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints()).error().message,
            validateText(c));
  EXPECT_NE(validateText(c).find("safety.singularity_slowdown_condition: 90 must be below "
                                 "safety.singularity_hold_condition"),
            std::string::npos)
      << validateText(c);
  c.workspace_max_mm[0] = -700;
  EXPECT_EQ(SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints()).error().message,
            validateText(c))
      << "both problems, in validate's order";
  EXPECT_EQ(validateText(SafetyConfig{}), "") << "the defaults are valid";
  c = {};
  c.workspace_max_mm[2] = 700;
  EXPECT_EQ(SafetyLimiter::create(c, m.T_flange_camera(), m.homeJoints()).error().message,
            "safety: the start camera pose is outside workspace box (check "
            "safety.workspace_*_mm and mapping.home_joints_deg)");
  JointsRad bad = m.homeJoints();
  bad[4] = degToRad(-120);
  EXPECT_EQ(SafetyLimiter::create({}, m.T_flange_camera(), bad).error().message,
            "safety: start joints are outside the IRB140's joint limits");
}

TEST(SafetyLimiter, HoldsWithoutFreshInput) {
  Rig rig;
  const core::Pose home = core::Pose::fromTransform(rig.mapping.T_base_camera_home());
  const core::TimestampNs t0 = 1'000'000'000;
  EXPECT_EQ(rig.limiter.step(std::nullopt, 0, t0).reason, HoldReason::kNoInput);
  EXPECT_FALSE(rig.limiter.step(home, t0, t0 + 4'000'000).hold);
  const LimitedTarget stale = rig.limiter.step(home, t0, t0 + 101'000'000);
  EXPECT_TRUE(stale.hold);
  EXPECT_EQ(stale.reason, HoldReason::kStaleInput);
  EXPECT_EQ(holdReasonName(stale.reason), "stale head pose");
}

TEST(SafetyLimiter, CutsStepsAndHoldsAtTheWorkspaceWall) {
  Rig rig;
  core::Pose goal = core::Pose::fromTransform(rig.mapping.T_base_camera_home());
  goal.position_mm.y() += 100;  // well inside the box; 100 mm away
  core::TimestampNs t = 1'000'000'000;
  rig.limiter.step(goal, t, t);
  t += 4'000'000;
  const LimitedTarget a = rig.limiter.step(goal, t, t);
  ASSERT_FALSE(a.hold) << holdReasonName(a.reason);
  // 4 ms at 500 mm/s: 2 mm, under the 10 mm per-step limit.
  EXPECT_NEAR((a.camera.position_mm - rig.mapping.T_base_camera_home().translation()).norm(), 2.0,
              1e-9);
  goal.position_mm.y() = 1000;  // beyond the box's 450 mm
  LimitedTarget out;
  for (int i = 0; i < 1000 && !out.hold; ++i) {
    t += 4'000'000;
    out = rig.limiter.step(goal, t, t);
  }
  EXPECT_TRUE(out.hold);
  EXPECT_EQ(out.reason, HoldReason::kOutsideWorkspace);
  EXPECT_LE(out.camera.position_mm.y(), rig.safety_config.workspace_max_mm[1]);
}

// The property test: long synthetic traces with 600 °/s turns, tracking dropouts and an
// exaggerated translation scale; no emitted target may break any limit.
TEST(SafetyLimiter, NoEmittedTargetEverViolatesALimit) {
  int walls = 0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Rig rig;
    rig.mapping_config.translation_scale = 4.0;  // pushes into the workspace walls
    rig.mapping = HeadToRobotMapping::create(rig.mapping_config).value();
    const SafetyConfig& c = rig.safety_config;
    const SyntheticHeadMotion motion({.seed = seed,
                                      .fast_segments = true,
                                      .peak_speed_deg_s = 600,
                                      .dropouts = true,
                                      .noise_deg = 0.02});
    PosePredictor predictor({.horizon_ms = 40});
    const JointLimits& lim = irb140Limits();
    const core::TimestampNs start = 5'000'000'000;
    constexpr core::DurationNs kStep = 4'000'000;  // the EGM rate
    std::optional<core::Pose> newest;
    LimitedTarget prev = rig.limiter.last();
    int emitted = 0, held = 0, stale = 0;
    int reasons[9] = {};
    for (core::DurationNs t = 0; t < core::sToNs(120); t += kStep) {
      if (motion.tracking(t)) {
        newest = motion.measured(t);
        newest->time_ns = start + t;
        predictor.addSample(*newest);
      }
      std::optional<core::Pose> desired;
      if (newest) desired = rig.mapping.map(*predictor.predict());
      const LimitedTarget out = rig.limiter.step(desired, newest ? newest->time_ns : 0, start + t);
      if (out.hold) {
        ++held;
        if (out.reason == HoldReason::kStaleInput) ++stale;
        ++reasons[static_cast<int>(out.reason)];
        ASSERT_EQ(out.camera.position_mm, prev.camera.position_mm);
        ASSERT_EQ(out.joints, prev.joints);
        continue;
      }
      ++emitted;
      const Eigen::Vector3d& p = out.camera.position_mm;
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(p[k], c.workspace_min_mm[static_cast<std::size_t>(k)]);
        ASSERT_LE(p[k], c.workspace_max_mm[static_cast<std::size_t>(k)]);
      }
      ASSERT_GE(std::hypot(p.x(), p.y()), c.min_base_distance_mm);
      const double dt = t == 0 ? 0.0 : core::nsToS(kStep);
      const double moved_mm = (p - prev.camera.position_mm).norm();
      ASSERT_LE(moved_mm, c.max_step_translation_mm + 1e-9);
      ASSERT_LE(moved_mm, c.max_speed_mm_s * dt + 1e-9);
      const double turned_deg =
          radToDeg(core::angularDistanceRad(out.camera.orientation, prev.camera.orientation));
      ASSERT_LE(turned_deg, c.max_step_rotation_deg + 1e-6);
      ASSERT_LE(turned_deg, c.max_rotation_speed_deg_s * dt + 1e-6);
      ASSERT_TRUE(withinLimits(out.joints));
      for (std::size_t j = 0; j < 6; ++j) {
        ASSERT_LE(std::abs(out.joints[j] - prev.joints[j]),
                  c.joint_speed_fraction * lim.max_speed_rad_s[j] * dt + 1e-12)
            << "J" << j + 1;
      }
      const Eigen::Isometry3d T = irb140Forward(out.joints) * rig.mapping.T_flange_camera();
      ASSERT_LT((T.translation() - p).norm(), 1e-6);
      const SingularityMeasure m = irb140Singularity(out.joints);
      ASSERT_TRUE(m.condition_number < c.singularity_hold_condition ||
                  m.condition_number <= prev.condition_number);
      ASSERT_TRUE(m.wrist_margin_rad >= degToRad(c.wrist_margin_deg) ||
                  m.wrist_margin_rad >= std::abs(prev.joints[4]));
      prev = out;
    }
    walls += reasons[static_cast<int>(HoldReason::kOutsideWorkspace)];
    EXPECT_GT(emitted, held) << "seed " << seed;  // the limiter must not just hold
    EXPECT_GT(stale, 0) << "seed " << seed;       // the dropouts were seen
  }
  EXPECT_GT(walls, 0);  // the workspace box was reached and held at
}

TEST(TelemetryRecords, ColumnsMatchDocsTelemetry) {
  EXPECT_EQ(HeadPoseRecord::kColumns.size(), HeadPoseRecord{}.row().size());
  EXPECT_EQ(RobotTargetRecord::kColumns[9], "hold_flag");
  LimitedTarget t;
  t.hold = true;
  t.reason = HoldReason::kSingularity;
  const auto row = RobotTargetRecord{7, t}.row();
  EXPECT_EQ(row[1].i, 7);
  EXPECT_EQ(row[9].i, 1);
  EXPECT_EQ(row[10].i, 8);
}

}  // namespace
}  // namespace periscope::robotlink
