// tests/test_analysis.cpp — analysis: parsers and their errors, interpolation, Ψ, τ, latency
// statistics, and `periscope analyze` end to end on run directories written by TelemetryWriter.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

#include "analysis/alignment.h"
#include "analysis/delay.h"
#include "analysis/latency_stats.h"
#include "analysis/log_readers.h"
#include "analysis/report.h"
#include "analysis/run_analysis.h"
#include "analysis/src/csv_table.h"
#include "analysis/src/interpolation.h"
#include "analysis/tracking_analysis.h"
#include "analysis/tracking_metrics.h"
#include "core/frames_csv.h"
#include "core/telemetry.h"
#include "test_support.h"

namespace periscope::analysis {
namespace {

namespace fs = std::filesystem;

// The documented head -> robot mapping (docs/frames.md), which the app passes to the analysis:
// x_base = -z_hmd, y_base = -x_hmd, z_base = y_hmd.
Eigen::Quaterniond hmdToBaseRotation() {
  Eigen::Matrix3d R_base_hmd;
  R_base_hmd << 0, 0, -1,  //
      -1, 0, 0,            //
      0, 1, 0;
  return Eigen::Quaterniond(R_base_hmd);
}

// Removed when the program exits unless PERISCOPE_KEEP_TEST_FILES is set (to look at reports).
fs::path scratchDir(const std::string& name) {
  return test::freshTempDir(name);
}

fs::path writeFile(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void expectValidSvg(const fs::path& p) {
  const std::string s = slurp(p);
  ASSERT_FALSE(s.empty()) << p;
  EXPECT_EQ(s.rfind("<?xml", 0), 0u) << p;
  EXPECT_NE(s.find("<svg"), std::string::npos) << p;
  EXPECT_NE(s.find("</svg>"), std::string::npos) << p;
  EXPECT_NE(s.find("<path"), std::string::npos) << p << " draws nothing";
}

void expectValidPng(const fs::path& p) {
  const std::string s = slurp(p);
  ASSERT_GT(s.size(), 100u) << p;
  EXPECT_EQ(s.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
  EXPECT_NE(s.find("IHDR"), std::string::npos) << p;
  EXPECT_NE(s.find("IEND"), std::string::npos) << p;
}

// ---- parsers ---------------------------------------------------------------------------------

TEST(Csv, ReadsColumnsByNameInAnyOrderIgnoringExtras) {
  const auto dir = scratchDir("csv_ok");
  const auto f = writeFile(dir, "head_pose.csv",
                           "qw,time_ns,extra,x_mm,y_mm,z_mm,qx,qy,qz,added_later\n"
                           "1,1000000000,7,1.5,2.5,3.5,0,0,0,9\n"
                           "1,1004000000,7,-1e1,2,3,0,0,0,9\n");
  auto poses = readTelemetryPoses(f);
  ASSERT_TRUE(poses.ok()) << poses.error().message;
  ASSERT_EQ(poses->poses.size(), 2u);
  EXPECT_EQ(poses->poses[0].time_ns, 1'000'000'000);
  EXPECT_DOUBLE_EQ(poses->poses[0].position_mm.x(), 1.5);
  EXPECT_DOUBLE_EQ(poses->poses[1].position_mm.x(), -10.0);
  EXPECT_DOUBLE_EQ(poses->poses[1].position_mm.z(), 3.0);
}

struct BrokenCase {
  std::string what;
  std::string text;
  std::string expect;  // "<line>: reason" fragment after the file name
};

// Every telemetry reader fails on the same three kinds of broken file, naming file and line.
TEST(Csv, EveryTelemetryReaderRejectsBrokenFilesWithFileLineAndReason) {
  const auto dir = scratchDir("csv_broken");
  struct Reader {
    std::string file;
    std::string header;
    std::string good_row;
    std::function<std::string(const fs::path&)> read;  // error message or "" on success
  };
  auto err = [](const auto& r) { return r.ok() ? std::string() : r.error().message; };
  const std::vector<Reader> readers = {
      {"head_pose.csv", "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz", "1,2,3,4,1,0,0,0",
       [&](const fs::path& p) { return err(readTelemetryPoses(p)); }},
      {"frames.csv",
       "display_index,pose_sample_ns,predicted_display_ns,camera_seq_index,capture_ns,"
       "robot_pose_ns,view_qw,view_qx,view_qy,view_qz,upload_ms,draw_ms,gpu_ms,swap_ns,"
       "missed_vsync_flag",
       "0,1,2,3,4,5,1,0,0,0,1.5,2.5,3.5,6,0",
       [&](const fs::path& p) { return err(readFramesCsv(p)); }},
      {"capture.csv", "seq_index,capture_ns,publish_ns,dropped_count", "0,1,2,0",
       [&](const fs::path& p) { return err(readCaptureCsv(p)); }},
      {"commands.csv", "seq_index,send_ns,reply_ns,round_trip_ms,robot_state_code", "0,1,2,3.5,0",
       [&](const fs::path& p) { return err(readCommandsCsv(p)); }},
      {"audio.csv",
       "time_ns,fill_frames,ratio,underrun_count,overrun_count,configured_buffering_ms,"
       "peak_left_db,peak_right_db,measured_latency_ms",
       "0,128,1.0,0,0,12.5,-6,-6,nan", [&](const fs::path& p) { return err(readAudioCsv(p)); }},
  };
  for (const Reader& r : readers) {
    SCOPED_TRACE(r.file);
    const fs::path p = dir / r.file;
    std::ofstream(p) << r.header << "\n" << r.good_row << "\n";
    EXPECT_EQ(r.read(p), "");

    std::ofstream(p) << "";
    EXPECT_EQ(r.read(p), p.string() + ":1: empty file: expected a header row of column names");

    // Drop the last column the reader needs from the header (and the row).
    std::string header = r.header, row = r.good_row;
    const std::string needed = r.file == "head_pose.csv"  ? "qz"
                               : r.file == "frames.csv"   ? "missed_vsync_flag"
                               : r.file == "capture.csv"  ? "dropped_count"
                               : r.file == "commands.csv" ? "round_trip_ms"
                                                          : "overrun_count";
    const auto at = header.find(needed);
    ASSERT_NE(at, std::string::npos);
    header.replace(at, needed.size(), "renamed");
    std::ofstream(p) << header << "\n" << row << "\n";
    EXPECT_EQ(r.read(p), p.string() + ":1: missing column '" + needed + "' in the header");

    // Text where the needed number should be, on line 3.
    std::string bad = row;
    const std::size_t commas = static_cast<std::size_t>(
        std::count(r.header.begin(), r.header.begin() + static_cast<std::ptrdiff_t>(at), ','));
    std::vector<std::string> fields;
    std::stringstream ss(row);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    fields[commas] = "abc";
    bad.clear();
    for (std::size_t i = 0; i < fields.size(); ++i) bad += (i ? "," : "") + fields[i];
    std::ofstream(p) << r.header << "\n" << row << "\n" << bad << "\n";
    EXPECT_EQ(r.read(p), p.string() + ":3: column '" + needed + "': 'abc' is not a number");

    // A row with the wrong number of fields, and a header with no rows.
    std::ofstream(p) << r.header << "\n" << row << ",1\n";
    EXPECT_NE(r.read(p).find(p.string() + ":2: "), std::string::npos);
    std::ofstream(p) << r.header << "\n";
    EXPECT_EQ(r.read(p), p.string() + ":2: no data rows after the header");
  }
}

TEST(Csv, PoseReaderRejectsBadOrientationAndBackwardsTime) {
  const auto dir = scratchDir("csv_pose_bad");
  const std::string header = "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  auto zero_q = writeFile(dir, "a.csv", header + "1,0,0,0,1,0,0,0\n2,0,0,0,0,0,0,0\n");
  auto r = readTelemetryPoses(zero_q);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(zero_q.string() + ":3: bad orientation"), std::string::npos)
      << r.error().message;
  auto back = writeFile(dir, "b.csv", header + "5,0,0,0,1,0,0,0\n4,0,0,0,1,0,0,0\n");
  r = readTelemetryPoses(back);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(back.string() + ":3: time goes backwards"), std::string::npos)
      << r.error().message;
  auto nan_time = writeFile(dir, "d.csv", header + "5,0,0,0,1,0,0,0\nnan,0,0,0,1,0,0,0\n");
  r = readTelemetryPoses(nan_time);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            nan_time.string() + ":3: column 'time_ns': 'nan' is not a finite number");
  // A repeated time stamp keeps the later row.
  auto dup =
      writeFile(dir, "c.csv", header + "5,1,0,0,1,0,0,0\n5,2,0,0,1,0,0,0\n6,3,0,0,1,0,0,0\n");
  r = readTelemetryPoses(dup);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->poses.size(), 2u);
  EXPECT_DOUBLE_EQ(r->poses[0].position_mm.x(), 2.0);
}

TEST(ThesisLog, ReadsUnderscoreEulerAndSpaceQuaternionLogs) {
  const auto dir = scratchDir("thesis_ok");
  // RAPID's WriteToFile: time_y_z_x_pitch_yaw_roll-style fields, radians; here order "pyr".
  const double pitch = core::degToRad(10), yaw = core::degToRad(-20), roll = core::degToRad(5);
  char line[256];
  std::snprintf(line, sizeof line, "0.5_-12.4_30_781.78_%.9f_%.9f_%.9f\n", pitch, yaw, roll);
  auto robot = writeFile(dir, "robot.txt",
                         std::string("# comment\n\n") + line + "0.6_-12.4_30_781.78_0_0_0\n");
  ThesisLogOptions o;
  o.euler_order = "pyr";
  auto r = readThesisLog(robot, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->poses.size(), 2u);
  EXPECT_EQ(r->poses[0].time_ns, 500'000'000);
  EXPECT_DOUBLE_EQ(r->poses[0].position_mm.x(), -12.4);
  const auto e = core::toEulerZyxDeg(r->poses[0].orientation);
  EXPECT_NEAR(e.pitch_deg, 10, 1e-6);
  EXPECT_NEAR(e.yaw_deg, -20, 1e-6);
  EXPECT_NEAR(e.roll_deg, 5, 1e-6);

  auto head = writeFile(dir, "head.txt", "0.0 1 2 3 0.7071068 0 0.7071068 0\n0.1 1 2 3 1 0 0 0\n");
  r = readThesisLog(head);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(core::toEulerZyxDeg(r->poses[0].orientation).pitch_deg, 90.0, 1e-3);
}

TEST(ThesisLog, BrokenLogsFailWithFileLineAndReason) {
  const auto dir = scratchDir("thesis_bad");
  auto empty = writeFile(dir, "empty.txt", "");
  auto r = readThesisLog(empty);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, empty.string() + ":1: empty file: no data rows");

  auto text = writeFile(dir, "text.txt", "0_1_2_3_0_0_0\n0.1_1_two_3_0_0_0\n");
  r = readThesisLog(text);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, text.string() + ":2: field 3: 'two' is not a number");

  auto ragged = writeFile(dir, "ragged.txt", "0 1 2 3 0 0 0\n0.1 1 2 3 0 0\n");
  r = readThesisLog(ragged);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, ragged.string() + ":2: 6 fields, the first row has 7");

  auto few = writeFile(dir, "few.txt", "\n0 1 2 3\n");
  r = readThesisLog(few);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(few.string() + ":2: 4 fields: expected 8"), std::string::npos)
      << r.error().message;

  ThesisLogOptions bad_order;
  bad_order.euler_order = "rrp";
  r = readThesisLog(text, bad_order);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("euler_order 'rrp'"), std::string::npos);
}

// ---- interpolation, alignment, Ψ -------------------------------------------------------------

TEST(Interpolation, UnevenTimeStampsAreExactForPiecewiseLinearData) {
  const std::vector<double> t = {0.0, 0.013, 0.015, 0.05, 0.051, 0.2};
  std::vector<double> v;
  for (double x : t) v.push_back(3.0 * x - 1.0);
  const std::vector<double> q = {0.0, 0.001, 0.014, 0.0145, 0.03, 0.0505, 0.1, 0.2};
  auto out = interpolateLinear(t, v, q);
  ASSERT_TRUE(out.ok()) << out.error().message;
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_NEAR((*out)[i], 3.0 * q[i] - 1.0, 1e-12);
  // Eq. 3 on a kink: halfway between (1, 10) and (3, 30) is 20.
  auto kink = interpolateLinear(std::vector<double>{0, 1, 3}, std::vector<double>{0, 10, 30},
                                std::vector<double>{2.0, 0.5});
  ASSERT_TRUE(kink.ok());
  EXPECT_DOUBLE_EQ((*kink)[0], 20.0);
  EXPECT_DOUBLE_EQ((*kink)[1], 5.0);
}

TEST(Interpolation, RejectsBadInputsWithAReason) {
  auto outside = interpolateLinear(std::vector<double>{0, 1}, std::vector<double>{0, 1},
                                   std::vector<double>{1.5});
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().message.find("outside"), std::string::npos);
  auto unordered = interpolateLinear(std::vector<double>{0, 1, 1}, std::vector<double>{0, 1, 2},
                                     std::vector<double>{0.5});
  ASSERT_FALSE(unordered.ok());
  EXPECT_NE(unordered.error().message.find("not strictly increasing at sample 2"),
            std::string::npos);
  auto one =
      interpolateLinear(std::vector<double>{0}, std::vector<double>{0}, std::vector<double>{0});
  EXPECT_FALSE(one.ok());
}

TEST(Psi, IdenticalSignalsGiveZeroAndAConstantGapGivesGapTimesDuration) {
  const std::vector<double> t = {0.0, 0.1, 0.25, 0.26, 1.0};  // uneven steps
  const std::vector<double> a = {1, -2, 5, 0, 3};
  EXPECT_DOUBLE_EQ(areaBetweenCurves(t, a, a), 0.0);
  std::vector<double> b = a;
  for (double& v : b) v += 2.5;
  EXPECT_NEAR(areaBetweenCurves(t, a, b), 2.5 * 1.0, 1e-12);
  // Eq. 6 by hand: |d| = 0, 1, 0 at t = 0, 1, 3 -> 0.5 * 1 * 1 + 0.5 * 2 * 1 = 1.5.
  EXPECT_DOUBLE_EQ(areaBetweenCurves(std::vector<double>{0, 1, 3}, std::vector<double>{0, 1, 0},
                                     std::vector<double>{0, 0, 0}),
                   1.5);
}

// A head-like motion: several sines per axis, `delay_s` late, at time 10 s + t.
core::Pose headPoseAt(double t, double delay_s) {
  const double u = t - delay_s;
  core::Pose p;
  p.time_ns = core::sToNs(10.0 + t);
  p.position_mm = {100 * std::sin(2 * core::kPi * 0.4 * u),
                   50 * std::sin(2 * core::kPi * 0.25 * u + 1),
                   80 * std::sin(2 * core::kPi * 0.33 * u + 2)};
  p.orientation = core::fromEulerZyx(core::EulerZyxDeg{10 * std::sin(2 * core::kPi * 0.2 * u + 1.5),
                                                       15 * std::sin(2 * core::kPi * 0.5 * u + 0.5),
                                                       30 * std::sin(2 * core::kPi * 0.3 * u)});
  return p;
}

// Samples headPoseAt at `rate_hz` with each step jittered by ±jitter_fraction.
std::vector<core::Pose> sineMotion(double duration_s, double rate_hz, double delay_s,
                                   double jitter_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-jitter_fraction, jitter_fraction);
  std::vector<core::Pose> out;
  for (double t = 0.0; t < duration_s; t += (1.0 + jitter(rng)) / rate_hz)
    out.push_back(headPoseAt(t, delay_s));
  return out;
}

TEST(Alignment, FittedOffsetAndFrameRotationRecoverTheReference) {
  const auto head = sineMotion(10, 200, 0.0, 0.3, 1);
  // The follower: the same motion seen from the robot base frame, shifted by a constant, with
  // the camera mounted at a fixed angle K0 to the head's axes.
  const Eigen::Quaterniond R = hmdToBaseRotation();
  const Eigen::Quaterniond K0 = core::fromEulerZyx(core::EulerZyxDeg{-90, 0, -90});
  std::vector<core::Pose> robot;
  for (const auto& p : head) {
    core::Pose q = p;
    q.position_mm = R * p.position_mm + Eigen::Vector3d(460, 0, 770);
    q.orientation = R * p.orientation * K0 * R.conjugate();
    robot.push_back(q);
  }
  TrackingOptions o;
  o.R_ref_follower = R.conjugate();
  auto r = analyzeTracking("aligned", head, robot, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->offsets_fitted);
  // x_hmd = -y_base, y_hmd = z_base, z_hmd = -x_base: offsets (0, -770, 460) undo the shift.
  EXPECT_NEAR(r->offsets[0], 0.0, 1e-6);
  EXPECT_NEAR(r->offsets[1], -770.0, 1e-6);
  EXPECT_NEAR(r->offsets[2], 460.0, 1e-6);
  EXPECT_NEAR(core::angularDistanceRad(r->orientation_offset, K0), 0.0, 1e-6);
  EXPECT_NEAR(r->metrics.psi_total, 0.0, 1e-6);
  for (int a = 0; a < kAxisCount; ++a) EXPECT_NEAR(r->metrics.axis[a].max_abs, 0.0, 1e-6);
  // Without the rotation the curves differ.
  o.R_ref_follower = Eigen::Quaterniond::Identity();
  auto wrong = analyzeTracking("unaligned", head, robot, o);
  ASSERT_TRUE(wrong.ok());
  EXPECT_GT(wrong->metrics.psi_total, 100.0);
}

// ---- τ ----------------------------------------------------------------------------------------

TEST(Delay, SineDelayedBy37point3MsIsFoundWithinHalfAMillisecond) {
  const double dt = 1.0 / 250.0, delay = 0.0373;
  std::vector<double> a, b;
  for (int i = 0; i < 250 * 20; ++i) {
    const double t = i * dt;
    a.push_back(std::sin(2 * core::kPi * 0.5 * t));
    b.push_back(std::sin(2 * core::kPi * 0.5 * (t - delay)));
  }
  const DelayEstimate e = estimateDelay(a, b, dt);
  EXPECT_TRUE(e.reliable) << e.reason;
  EXPECT_NEAR(e.delay_s, delay, 0.0005);
  EXPECT_GT(e.peak_correlation, 0.99);
  EXPECT_GE(e.peak_to_sidelobe, 2.0);
  // The follower leading gives a negative delay.
  const DelayEstimate lead = estimateDelay(b, a, dt);
  EXPECT_TRUE(lead.reliable) << lead.reason;
  EXPECT_NEAR(lead.delay_s, -delay, 0.0005);
}

TEST(Delay, IdenticalSignalsHaveZeroDelay) {
  std::vector<double> a;
  for (int i = 0; i < 2000; ++i) a.push_back(std::sin(i * 0.01) + 0.3 * std::sin(i * 0.037));
  const DelayEstimate e = estimateDelay(a, a, 0.004);
  EXPECT_TRUE(e.reliable) << e.reason;
  EXPECT_NEAR(e.delay_s, 0.0, 1e-9);
}

TEST(Delay, UncorrelatedNoiseGivesNoReliableDelay) {
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> a, b;
  for (int i = 0; i < 5000; ++i) {
    a.push_back(n(rng));
    b.push_back(n(rng));
  }
  const DelayEstimate e = estimateDelay(a, b, 0.004);
  EXPECT_FALSE(e.reliable);
  EXPECT_NE(e.reason.find("peak correlation"), std::string::npos) << e.reason;
  EXPECT_LT(e.peak_correlation, 0.2);
}

// Two unrelated slow drifts correlate by chance; the significance test (Bartlett's N_eff)
// keeps them from passing as a delay. Measured: 1 of 100 such pairs still passes.
TEST(Delay, UnrelatedSlowDriftsRarelyPassAsADelay) {
  int reliable = 0, not_significant = 0;
  for (unsigned seed = 1; seed <= 50; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<double> a, b;
    double fa = 0.0, fb = 0.0;
    for (int i = 0; i < 5000; ++i) {  // first-order low-pass, time constant 4 s at 250 Hz
      fa += 0.001 * (n(rng) - fa);
      fb += 0.001 * (n(rng) - fb);
      a.push_back(fa);
      b.push_back(fb);
    }
    const DelayEstimate e = estimateDelay(a, b, 0.004);
    if (e.reliable) ++reliable;
    if (e.reason.find("too short for a significant delay") != std::string::npos) ++not_significant;
  }
  EXPECT_LE(reliable, 2);
  EXPECT_GE(not_significant, 1);
}

TEST(Delay, ConstantAndRampSignalsGiveNoReliableDelay) {
  std::vector<double> constant(1000, 3.0), ramp, wave;
  for (int i = 0; i < 1000; ++i) {
    ramp.push_back(i * 0.5);
    wave.push_back(std::sin(i * 0.05));
  }
  EXPECT_EQ(estimateDelay(constant, wave, 0.004).reason, "a signal is constant");
  const DelayEstimate r = estimateDelay(ramp, ramp, 0.004);
  EXPECT_FALSE(r.reliable);
  EXPECT_FALSE(r.reason.empty());
}

TEST(Delay, TrackingPairOnUnevenTimeStampsFindsTheDelayOnEveryAxis) {
  const auto head = sineMotion(20, 250, 0.0, 0.4, 7);
  const auto robot = sineMotion(20.5, 240, 0.0373, 0.4, 8);
  auto r = analyzeTracking("delayed", head, robot);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->reliable_axes, 6);
  for (int a = 0; a < kAxisCount; ++a) {
    EXPECT_TRUE(r->delay[a].reliable) << axisName(a) << ": " << r->delay[a].reason;
    EXPECT_NEAR(r->delay[a].delay_s, 0.0373, 0.001) << axisName(a);
  }
  EXPECT_NEAR(r->tau_median_reliable_s, 0.0373, 0.001);
  EXPECT_NEAR(r->tau_sum_reliable_s, 6 * 0.0373, 0.006);
  EXPECT_GT(r->metrics.psi_total, 0.0);
}

TEST(Delay, LogsThatDoNotOverlapAreAnError) {
  auto a = sineMotion(2, 100, 0, 0, 1);
  auto b = a;
  for (auto& p : b) p.time_ns += core::sToNs(100);
  auto r = analyzeTracking("apart", a, b);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("do not overlap"), std::string::npos);
}

// ---- latency statistics -----------------------------------------------------------------------

TEST(Latency, PercentilesInterpolateBetweenRanks) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  v.push_back(std::nan(""));
  const Distribution d = makeDistribution("x", "ms", v);
  EXPECT_EQ(d.samples.size(), 100u);
  EXPECT_DOUBLE_EQ(d.p50, 50.5);
  EXPECT_DOUBLE_EQ(d.p95, 95.05);
  EXPECT_DOUBLE_EQ(d.p99, 99.01);
  EXPECT_DOUBLE_EQ(d.max, 100);
  EXPECT_DOUBLE_EQ(d.mean, 50.5);
}

TEST(Latency, FrameStatsGiveMotionToPhotonGlassToGlassLateAndSkipped) {
  FramesLog f;
  std::int64_t swap = 1'000'000'000;
  for (int i = 0; i < 100; ++i) {
    swap += (i == 50) ? 3 * 16'666'667 : 16'666'667;  // one interval skips two refreshes
    f.swap_ns.push_back(swap);
    f.pose_sample_ns.push_back(swap - 20'000'000);
    f.capture_ns.push_back(swap - 45'000'000);
    f.upload_ms.push_back(1.0);
    f.draw_ms.push_back(2.0);
    f.gpu_ms.push_back(3.0);
    f.missed_vsync.push_back(i == 50 || i == 70);
  }
  const FrameStats s = frameStats(f);
  EXPECT_EQ(s.frame_count, 100u);
  EXPECT_EQ(s.late_frames, 2u);
  EXPECT_EQ(s.skipped_refreshes, 2u);
  EXPECT_NEAR(s.median_frame_time_ms, 16.667, 1e-3);
  ASSERT_EQ(s.stages.size(), 6u);
  EXPECT_EQ(s.stages[4].name, "motion-to-photon");
  EXPECT_DOUBLE_EQ(s.stages[4].p99, 20.0);
  EXPECT_EQ(s.stages[5].name, "glass-to-glass");
  EXPECT_DOUBLE_EQ(s.stages[5].p50, 45.0);
  EXPECT_NEAR(s.stages[3].max, 50.0, 1e-3);
}

// frames.csv as the run writes it today (every column) gives the camera, pose-at-capture,
// correction and hold columns too; an older log without them reads as before, those empty.
TEST(Csv, FramesReaderGivesTheNewerColumnsWhenTheFileHasThem) {
  const auto dir = scratchDir("frames_columns");
  std::string header;
  for (const auto name : core::kFramesCsvColumns)
    header += (header.empty() ? "" : ",") + std::string(name);
  std::vector<std::string> rows(2);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < core::kFramesCsvColumns.size(); ++c) {
      const auto column = static_cast<core::FramesColumn>(c);
      std::string cell = std::to_string(10 * r + c + 1);
      if (column == core::FramesColumn::kViewQw) cell = "1";
      if (column == core::FramesColumn::kViewQx || column == core::FramesColumn::kViewQy ||
          column == core::FramesColumn::kViewQz)
        cell = "0";
      if (column == core::FramesColumn::kCameraSeqIndex && r == 1) cell = "-1";
      if (column == core::FramesColumn::kRobotPoseNs && r == 1) cell = "0";
      if (column == core::FramesColumn::kCorrectionDeg) cell = r == 0 ? "2.5" : "0";
      if (column == core::FramesColumn::kHoldFlag) cell = r == 0 ? "0" : "1";
      rows[r] += (c ? "," : "") + cell;
    }
  }
  const fs::path p = writeFile(dir, "frames.csv", header + "\n" + rows[0] + "\n" + rows[1] + "\n");
  auto f = readFramesCsv(p);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const auto index = [](core::FramesColumn c) { return static_cast<std::int64_t>(c) + 1; };
  EXPECT_EQ(f->camera_seq_index,
            (std::vector<std::int64_t>{index(core::FramesColumn::kCameraSeqIndex), -1}));
  EXPECT_EQ(f->robot_pose_ns,
            (std::vector<std::int64_t>{index(core::FramesColumn::kRobotPoseNs), 0}));
  EXPECT_EQ(f->correction_deg, (std::vector<double>{2.5, 0.0}));
  EXPECT_EQ(f->hold, (std::vector<bool>{false, true}));
  EXPECT_EQ(f->capture_ns.size(), 2u);

  const fs::path old = writeFile(
      dir, "old_frames.csv",
      "display_index,pose_sample_ns,predicted_display_ns,capture_ns,view_qw,view_qx,view_qy,"
      "view_qz,upload_ms,draw_ms,gpu_ms,swap_ns,missed_vsync_flag\n"
      "0,1,2,4,1,0,0,0,1.5,2.5,3.5,6,0\n");
  auto o = readFramesCsv(old);
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_EQ(o->capture_ns.size(), 1u);
  EXPECT_TRUE(o->camera_seq_index.empty() && o->robot_pose_ns.empty() &&
              o->correction_deg.empty() && o->hold.empty());
}

// The first frames of a run have no head sample and no camera frame yet (0 in frames.csv):
// they are frames, but not latency samples.
TEST(Latency, FramesBeforeTheFirstSampleAreNoLatencySamples) {
  FramesLog f;
  for (int i = 0; i < 10; ++i) {
    const std::int64_t swap = 5'000'000'000 + i * 16'666'667;
    f.swap_ns.push_back(swap);
    f.pose_sample_ns.push_back(i < 2 ? 0 : swap - 20'000'000);
    f.capture_ns.push_back(i < 3 ? 0 : swap - 45'000'000);
    f.upload_ms.push_back(1.0);
    f.draw_ms.push_back(2.0);
    f.gpu_ms.push_back(3.0);
    f.missed_vsync.push_back(false);
  }
  const FrameStats s = frameStats(f);
  EXPECT_EQ(s.frame_count, 10u);
  EXPECT_EQ(s.stages[4].samples.size(), 8u);
  EXPECT_DOUBLE_EQ(s.stages[4].max, 20.0);
  EXPECT_EQ(s.stages[5].samples.size(), 7u);
  EXPECT_DOUBLE_EQ(s.stages[5].max, 45.0);
}

// ---- end to end: run directories written by the real TelemetryWriter -------------------------

using test::runPeriscope;

// A 20 s run: the head moves; the robot follows in its base frame 80 ms late; the target leads
// the actual pose by 50 ms; 60 Hz frames with 20 ms motion-to-photon and 45 ms glass-to-glass.
void writeRun(const fs::path& dir, core::TelemetryFormat format = core::TelemetryFormat::kCsv) {
  auto w = core::TelemetryWriter::open(dir, {.queue_capacity_records = 1 << 15, .format = format});
  ASSERT_TRUE(w.ok()) << w.error().message;
  auto head =
      (*w)->addStream("head_pose", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
  auto target =
      (*w)->addStream("robot_target", {"time_ns", "seq_index", "x_mm", "y_mm", "z_mm", "qw", "qx",
                                       "qy", "qz", "hold_flag", "hold_reason_code"});
  auto state =
      (*w)->addStream("robot_state", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz",
                                      "j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"});
  auto frames = (*w)->addStream(
      "frames", {"display_index", "pose_sample_ns", "predicted_display_ns", "camera_seq_index",
                 "capture_ns", "robot_pose_ns", "view_qw", "view_qx", "view_qy", "view_qz",
                 "upload_ms", "draw_ms", "gpu_ms", "swap_ns", "missed_vsync_flag"});
  auto capture =
      (*w)->addStream("capture", {"seq_index", "capture_ns", "publish_ns", "dropped_count"});
  auto commands = (*w)->addStream(
      "commands", {"seq_index", "send_ns", "reply_ns", "round_trip_ms", "robot_state_code"});
  ASSERT_TRUE(head.ok() && target.ok() && state.ok() && frames.ok() && capture.ok() &&
              commands.ok());

  const Eigen::Quaterniond R = hmdToBaseRotation();
  auto toBase = [&](const core::Pose& p) {
    core::Pose q = p;
    q.position_mm = R * p.position_mm + Eigen::Vector3d(460, 0, 770);
    q.orientation = R * p.orientation * R.conjugate();
    return q;
  };
  auto push = [](core::TelemetryStream* s, const core::Pose& p, bool with_seq) {
    const auto& q = p.orientation;
    const auto& x = p.position_mm;
    bool ok = with_seq ? s->push({p.time_ns, std::int64_t{0}, x.x(), x.y(), x.z(), q.w(), q.x(),
                                  q.y(), q.z(), 0, 0})
                       : s->push({p.time_ns, x.x(), x.y(), x.z(), q.w(), q.x(), q.y(), q.z(), 0.0,
                                  0.0, 0.0, 0.0, 0.0, 0.0});
    return ok;
  };
  for (const auto& p : sineMotion(20, 250, 0.0, 0.3, 3))
    (*head)->push({p.time_ns, p.position_mm.x(), p.position_mm.y(), p.position_mm.z(),
                   p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()});
  for (const auto& p : sineMotion(20, 250, 0.030, 0.3, 4)) push(*target, toBase(p), true);
  for (const auto& p : sineMotion(20, 250, 0.080, 0.3, 5)) push(*state, toBase(p), false);
  // The view shown at each swap: the head's orientation 60 ms earlier, in the base frame, seen
  // through a camera mounted at a fixed angle to the head's axes.
  const Eigen::Quaterniond K0 = core::fromEulerZyx(core::EulerZyxDeg{-90, 0, -90});
  std::int64_t swap = core::sToNs(10.0);
  for (int i = 0; i < 1200; ++i) {
    swap += 16'666'667;
    const Eigen::Quaterniond v =
        R * headPoseAt(core::nsToS(swap) - 10.0, 0.060).orientation * K0 * R.conjugate();
    (*frames)->push({i, swap - 20'000'000, swap, i, swap - 45'000'000, swap - 30'000'000, v.w(),
                     v.x(), v.y(), v.z(), 1.2, 2.3, 3.4, swap, i % 100 == 0 ? 1 : 0});
    (*capture)->push({i, swap - 45'000'000, swap - 44'000'000, 0});
  }
  for (int i = 0; i < 400; ++i)
    (*commands)->push(
        {i, std::int64_t{i} * 4'000'000, std::int64_t{i} * 4'000'000 + 900'000, 0.9, 0});
  w->reset();
}

TEST(AnalyzeCommand, RunDirectoryGivesReportWithSvgPlotsAndTheRightDelays) {
  const auto dir = scratchDir("run_svg");
  writeRun(dir);
  const auto r = runPeriscope("analyze " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("head vs robot"), std::string::npos) << r.out;
  // The command maps HMD axes to base axes with the robot link's R_base_hmd by default.
  const std::size_t head_vs_robot = r.out.find("head vs robot");
  EXPECT_NE(r.out.find("(median of 6 reliable axes)", head_vs_robot), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("motion-to-photon: p50 20.00 ms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("glass-to-glass: p50 45.00 ms"), std::string::npos) << r.out;

  const fs::path report = dir / "report";
  const std::string md = slurp(report / "report.md");
  const std::string html = slurp(report / "report.html");
  EXPECT_NE(md.find("# Periscope run analysis"), std::string::npos);
  EXPECT_NE(md.find("| total |"), std::string::npos) << md;
  EXPECT_NE(html.find("<table>"), std::string::npos);
  EXPECT_NE(html.find("</html>"), std::string::npos);

  // The delays the run was built with, from the library on the same directory.
  const std::vector<fs::path> inputs = {dir};
  AnalyzeOptions options;
  options.R_base_hmd = hmdToBaseRotation();
  auto results = analyzeInputs(inputs, options);
  ASSERT_TRUE(results.ok()) << results.error().message;
  ASSERT_EQ(results->tracking.size(), 3u);
  EXPECT_NEAR(results->tracking[0].tau_median_reliable_s, 0.080, 0.002);
  EXPECT_EQ(results->tracking[0].reliable_axes, 6);
  EXPECT_NEAR(results->tracking[1].tau_median_reliable_s, 0.050, 0.002);
  // Head vs displayed view: orientation only, 60 ms.
  const TrackingResult& view = results->tracking[2];
  EXPECT_EQ(view.reliable_axes, 3);
  EXPECT_FALSE(view.compared[0]);
  EXPECT_EQ(view.delay[0].reason, "not logged by the follower");
  EXPECT_NEAR(view.tau_median_reliable_s, 0.060, 0.002);
  EXPECT_DOUBLE_EQ(view.metrics.axis[0].psi, 0.0);
  ASSERT_TRUE(results->frames.has_value());
  EXPECT_EQ(results->frames->late_frames, 12u);

  std::size_t svgs = 0;
  for (const auto& e : fs::directory_iterator(report / "plots"))
    if (e.path().extension() == ".svg") {
      expectValidSvg(e.path());
      ++svgs;
      EXPECT_NE(md.find("plots/" + e.path().filename().string()), std::string::npos)
          << e.path() << " is not referenced in the report";
    }
  // Two figures per tracking pair, the frame-time histogram and the latency CDFs.
  EXPECT_EQ(svgs, 8u);
  EXPECT_TRUE(fs::exists(report / "plots" / "frame_time_histogram.svg"));
  EXPECT_TRUE(fs::exists(report / "plots" / "latency_cdf.svg"));
}

// The same run recorded as run.mcap: `periscope analyze` on it prints the same tables, digit for
// digit, as on the CSV files `periscope export --csv` makes of it.
TEST(AnalyzeCommand, McapRunGivesTheSameTablesAsItsCsvExport) {
  const auto dir = scratchDir("run_mcap");
  writeRun(dir, core::TelemetryFormat::kMcap);
  ASSERT_TRUE(fs::exists(dir / "run.mcap"));
  ASSERT_FALSE(fs::exists(dir / "frames.csv"));
  const auto on_mcap = runPeriscope("analyze " + dir.string());
  ASSERT_EQ(on_mcap.exit_code, 0) << on_mcap.out;
  const auto exported = scratchDir("run_mcap_export");
  const auto e = runPeriscope("export " + dir.string() + " --csv --out " + exported.string());
  ASSERT_EQ(e.exit_code, 0) << e.out;
  ASSERT_TRUE(fs::exists(exported / "frames.csv"));
  const auto on_csv = runPeriscope("analyze " + exported.string());
  ASSERT_EQ(on_csv.exit_code, 0) << on_csv.out;
  auto tables = [](std::string out, const fs::path& folder) {
    for (std::size_t at; (at = out.find(folder.string())) != std::string::npos;) {
      out.replace(at, folder.string().size(), "RUN");
    }
    return out;
  };
  EXPECT_EQ(tables(on_mcap.out, dir), tables(on_csv.out, exported));
  EXPECT_NE(on_mcap.out.find("motion-to-photon: p50 20.00 ms"), std::string::npos) << on_mcap.out;
}

// The thesis's logs as it recorded them: the Oculus log in the HMD frame, the RAPID log (30 mm
// and 781.78 mm off, tool0 mounted at an angle) in the robot base frame, 150 ms late.
std::string thesisRobotLog(bool in_base_frame) {
  const Eigen::Quaterniond R = in_base_frame ? hmdToBaseRotation() : Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond K0 = core::fromEulerZyx(core::EulerZyxDeg{0, 80, 180});
  std::string robot;
  char line[256];
  for (const auto& p : sineMotion(12, 50, 0.150, 0.2, 12)) {
    const Eigen::Vector3d x = R * p.position_mm + Eigen::Vector3d(30, -781.78, 12.4);
    const auto e = core::toEulerZyxRad(R * p.orientation * R.conjugate() * K0);
    std::snprintf(line, sizeof line, "%.4f_%.3f_%.3f_%.3f_%.6f_%.6f_%.6f\n", core::nsToS(p.time_ns),
                  x.x(), x.y(), x.z(), e.pitch_rad, e.yaw_rad, e.roll_rad);
    robot += line;
  }
  return robot;
}

TEST(AnalyzeCommand, PngPlotsAndThesisLogPairWithTheRobotLogInTheBaseFrame) {
  const auto dir = scratchDir("thesis_png");
  std::string head;
  char line[256];
  for (const auto& p : sineMotion(12, 30, 0.0, 0.2, 11)) {  // the thesis logged at 30 Hz
    const auto e = core::toEulerZyxRad(p.orientation);
    std::snprintf(line, sizeof line, "%.4f %.3f %.3f %.3f %.6f %.6f %.6f\n", core::nsToS(p.time_ns),
                  p.position_mm.x(), p.position_mm.y(), p.position_mm.z(), e.roll_rad, e.pitch_rad,
                  e.yaw_rad);
    head += line;
  }
  const auto h = writeFile(dir, "oculus.txt", head);
  const auto rb = writeFile(dir, "robot.txt", thesisRobotLog(true));
  const auto out = dir / "out";
  auto r = runPeriscope("analyze " + h.string() + " " + rb.string() +
                        " --thesis-robot-euler pyr --plot-format png -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("oculus.txt vs robot.txt"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tau 150."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(median of 6 reliable axes)"), std::string::npos) << r.out;
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "plots"))
    if (e.path().extension() == ".png") {
      expectValidPng(e.path());
      ++pngs;
    }
  EXPECT_EQ(pngs, 2u);
  EXPECT_TRUE(fs::exists(out / "report.md"));
  EXPECT_TRUE(fs::exists(out / "report.html"));

  // Every axis, from the library: the known delay, positions back on the head's.
  AnalyzeOptions options;
  options.R_base_hmd = hmdToBaseRotation();
  options.thesis_follower.euler_order = "pyr";
  const std::vector<fs::path> inputs = {h, rb};
  auto results = analyzeInputs(inputs, options);
  ASSERT_TRUE(results.ok()) << results.error().message;
  const TrackingResult& t = results->tracking.at(0);
  for (int a = 0; a < kAxisCount; ++a) {
    EXPECT_TRUE(t.delay[a].reliable) << axisName(a) << ": " << t.delay[a].reason;
    EXPECT_NEAR(t.delay[a].delay_s, 0.150, 0.002) << axisName(a);
  }
  // Without the mapping the base-frame log is compared axis by axis with the head's: wrong.
  options.R_base_hmd = Eigen::Quaterniond::Identity();
  auto unmapped = analyzeInputs(inputs, options);
  ASSERT_TRUE(unmapped.ok()) << unmapped.error().message;
  EXPECT_GT(unmapped->tracking.at(0).metrics.psi_total, 3 * t.metrics.psi_total);

  // Two logs in one frame: --hmd-to-base 1 0 0 0.
  const auto same = writeFile(dir, "robot_hmd.txt", thesisRobotLog(false));
  r = runPeriscope("analyze " + h.string() + " " + same.string() +
                   " --thesis-robot-euler pyr --hmd-to-base 1 0 0 0 -o " + (dir / "o2").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("tau 150."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(median of 6 reliable axes)"), std::string::npos) << r.out;
}

TEST(AnalyzeCommand, BrokenOrEmptyInputsFailNamingTheFileAndLine) {
  const auto dir = scratchDir("run_broken");
  writeRun(dir);
  {
    std::ofstream f(dir / "frames.csv", std::ios::app);
    f << "1,2,x\n";
  }
  auto r = runPeriscope("analyze " + dir.string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find((dir / "frames.csv").string() + ":1202: 3 fields, the header has 15"),
            std::string::npos)
      << r.out;

  // A stage that never ran leaves a header-only file: skipped with a note, not an error.
  const auto partial = scratchDir("run_partial");
  writeRun(partial);
  {
    std::ofstream f(partial / "robot_state.csv");
    f << "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n";
  }
  r = runPeriscope("analyze " + partial.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  const std::string md = slurp(partial / "report" / "report.md");
  EXPECT_NE(md.find("robot_state.csv has no records; skipped"), std::string::npos) << md;
  EXPECT_NE(md.find("head vs robot not compared"), std::string::npos) << md;

  const auto empty = scratchDir("run_empty");
  r = runPeriscope("analyze " + empty.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("nothing to analyse"), std::string::npos) << r.out;

  // A text file in a run folder is not guessed to be a thesis log; named, it is one.
  const auto lonely = writeFile(empty, "lonely.txt", "0 1 2 3 0 0 0\n");
  r = runPeriscope("analyze " + empty.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("nothing to analyse"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ignored 1 other file(s)"), std::string::npos) << r.out;
  r = runPeriscope("analyze " + lonely.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("needs a partner"), std::string::npos) << r.out;

  r = runPeriscope("analyze /nonexistent/run");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("/nonexistent/run: no such file or directory"), std::string::npos) << r.out;
}

// ---- frames, angles and damaged runs ----------------------------------------------------------

TEST(OperatorAngles, YawAboutUpThenPitchThenRollWithNoSingularityInAHeadTurn) {
  for (double yaw : {-179.0, -120.0, -93.6, -90.0, 0.0, 45.0, 90.0, 120.0, 179.0})
    for (double pitch : {-60.0, 0.0, 30.0})
      for (double roll : {-20.0, 0.0, 10.0}) {
        const Eigen::Quaterniond q = fromOperatorAngles({roll, pitch, yaw});
        const OperatorAnglesDeg a = operatorAnglesDeg(q);
        EXPECT_NEAR(a.yaw_deg, yaw, 1e-9);
        EXPECT_NEAR(a.pitch_deg, pitch, 1e-9);
        EXPECT_NEAR(a.roll_deg, roll, 1e-9);
      }
  // Turning left about the HMD's up axis (y) is positive yaw; looking up is positive pitch.
  const Eigen::Quaterniond left(Eigen::AngleAxisd(core::degToRad(100), Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(operatorAnglesDeg(left).yaw_deg, 100, 1e-9);
  EXPECT_NEAR(operatorAnglesDeg(left).roll_deg, 0, 1e-9);
  const Eigen::Quaterniond up(Eigen::AngleAxisd(core::degToRad(25), Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(operatorAnglesDeg(up).pitch_deg, 25, 1e-9);
  // Looking straight up is the one singular pose: the whole turn goes to yaw.
  const OperatorAnglesDeg lock = operatorAnglesDeg(fromOperatorAngles({15, 90, 30}));
  EXPECT_NEAR(lock.pitch_deg, 90, 1e-6);
  EXPECT_NEAR(lock.roll_deg, 0, 1e-9);
}

TEST(RotationErrors, GeodesicAngleAndItsComponentsInTheHeadsAxes) {
  const Eigen::Quaterniond ref = fromOperatorAngles({0, 10, 100});
  // The follower lags 12° about the up axis and 5° about the head's right axis.
  const Eigen::Quaterniond lag =
      Eigen::Quaterniond(Eigen::AngleAxisd(core::degToRad(-12), Eigen::Vector3d::UnitY()));
  const std::vector<Eigen::Quaterniond> a = {ref, ref};
  const std::vector<Eigen::Quaterniond> b = {
      ref * lag,
      ref * Eigen::Quaterniond(Eigen::AngleAxisd(core::degToRad(5), Eigen::Vector3d::UnitX()))};
  const RotationErrors e = rotationErrors(a, b);
  EXPECT_NEAR(e.angle_deg[0], 12, 1e-9);
  EXPECT_NEAR(e.component_deg[0][2], 12, 1e-9);  // yaw: reference ahead by 12°
  EXPECT_NEAR(e.component_deg[0][1], 0, 1e-9);
  EXPECT_NEAR(e.angle_deg[1], 5, 1e-9);
  EXPECT_NEAR(e.component_deg[1][1], -5, 1e-9);  // pitch
  // q and −q are one rotation: no 360° error.
  const std::vector<Eigen::Quaterniond> c = {Eigen::Quaterniond(-ref.coeffs())};
  const std::vector<Eigen::Quaterniond> d = {ref};
  EXPECT_NEAR(rotationErrors(c, d).angle_deg[0], 0, 1e-6);
}

// The operator turns the head ±120° (past the old Z-Y-X singularity at 90°), nods and tilts;
// the robot follows in its base frame 80 ms late with the camera mounted at an angle.
core::Pose wideYawPoseAt(double t, double delay_s) {
  const double u = t - delay_s;
  core::Pose p;
  p.time_ns = core::sToNs(50.0 + t);
  p.position_mm = {90 * std::sin(2 * core::kPi * 0.31 * u),
                   40 * std::sin(2 * core::kPi * 0.23 * u + 1),
                   70 * std::sin(2 * core::kPi * 0.41 * u + 2)};
  p.orientation = fromOperatorAngles({12 * std::sin(2 * core::kPi * 0.53 * u + 2),
                                      20 * std::sin(2 * core::kPi * 0.37 * u + 1),
                                      120 * std::sin(2 * core::kPi * 0.17 * u)});
  return p;
}

std::string poseCsv(const std::vector<core::Pose>& poses) {
  std::string text = "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  char line[256];
  for (const auto& p : poses) {
    const auto& q = p.orientation;
    std::snprintf(line, sizeof line, "%lld,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f\n",
                  static_cast<long long>(p.time_ns), p.position_mm.x(), p.position_mm.y(),
                  p.position_mm.z(), q.w(), q.x(), q.y(), q.z());
    text += line;
  }
  return text;
}

void writeWideYawRun(const fs::path& dir) {
  const Eigen::Quaterniond R = hmdToBaseRotation();
  const Eigen::Quaterniond K0 = core::fromEulerZyx(core::EulerZyxDeg{-90, 0, -90});
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<core::Pose> head, robot;
  for (double t = 0; t < 30.0; t += (1.0 + jitter(rng)) / 250.0)
    head.push_back(wideYawPoseAt(t, 0));
  for (double t = 0; t < 30.0; t += (1.0 + jitter(rng)) / 250.0) {
    core::Pose p = wideYawPoseAt(t, 0.080);
    p.position_mm = R * p.position_mm + Eigen::Vector3d(470, 0, 825);
    p.orientation = R * p.orientation * R.conjugate() * K0;
    robot.push_back(p);
  }
  writeFile(dir, "head_pose.csv", poseCsv(head));
  writeFile(dir, "robot_state.csv", poseCsv(robot));
}

TEST(AnalyzeRun, HeadYawSweepingPlusMinus120DegreesGivesTheDelayOnEveryAxis) {
  const auto dir = scratchDir("wide_yaw");
  writeWideYawRun(dir);
  const std::vector<fs::path> inputs = {dir};
  AnalyzeOptions options;
  options.R_base_hmd = hmdToBaseRotation();
  auto results = analyzeInputs(inputs, options);
  ASSERT_TRUE(results.ok()) << results.error().message;
  const TrackingResult& t = results->tracking.at(0);
  for (int a = 0; a < kAxisCount; ++a) {
    EXPECT_TRUE(t.delay[a].reliable) << axisName(a) << ": " << t.delay[a].reason;
    EXPECT_NEAR(t.delay[a].delay_s, 0.080, 0.001) << axisName(a);
  }
  const auto& yaw = t.reference.axis[static_cast<int>(Axis::kYaw)];
  EXPECT_GT(*std::max_element(yaw.begin(), yaw.end()), 119.0);
  EXPECT_LT(*std::min_element(yaw.begin(), yaw.end()), -119.0);
  // The true error: the angle between the head now and 80 ms ago.
  double true_max_deg = 0;
  for (double u = 0; u < 30.0; u += 0.001)
    true_max_deg = std::max(
        true_max_deg, core::radToDeg(core::angularDistanceRad(
                          wideYawPoseAt(u, 0).orientation, wideYawPoseAt(u, 0.080).orientation)));
  EXPECT_GT(true_max_deg, 5.0);
  EXPECT_LE(t.metrics.rotation.max_abs, true_max_deg + 0.5);
  EXPECT_GT(t.metrics.rotation.max_abs, true_max_deg - 0.5);
  for (int a = 3; a < kAxisCount; ++a)
    EXPECT_LE(t.metrics.axis[a].max_abs, true_max_deg + 0.5) << axisName(a);
}

// scripts/check_analysis.py recomputes the pair in plain Python from the CSV files: Ψ within
// 0.5 % and τ within 1 ms on every axis, on both synthetic runs.
TEST(AnalyzeRun, AnIndependentPythonImplementationAgrees) {
  if (test::runCommand("python3 -c pass").exit_code != 0) GTEST_SKIP() << "no python3";
  const auto wide = scratchDir("check_wide_yaw");
  writeWideYawRun(wide);
  const auto sines = scratchDir("check_sines");
  writeRun(sines);
  for (const fs::path& dir : {wide, sines}) {
    SCOPED_TRACE(dir.string());
    const std::vector<fs::path> inputs = {dir};
    AnalyzeOptions options;
    options.R_base_hmd = hmdToBaseRotation();
    auto results = analyzeInputs(inputs, options);
    ASSERT_TRUE(results.ok()) << results.error().message;
    const TrackingResult& t = results->tracking.at(0);
    const auto py = test::runCommand("python3 " + std::string(PERISCOPE_SOURCE_DIR) +
                                     "/scripts/check_analysis.py " + dir.string());
    ASSERT_EQ(py.exit_code, 0) << py.out;
    std::istringstream lines(py.out);
    int axes = 0;
    for (std::string name, psi_word, tau_word; lines >> name >> psi_word;) {
      if (name == "total") break;
      double psi = 0, tau_ms = 0;
      std::string rest;
      lines >> psi >> tau_word >> tau_ms;
      std::getline(lines, rest);
      int a = 0;
      while (a < kAxisCount && axisName(a) != name) ++a;
      ASSERT_LT(a, kAxisCount) << name;
      EXPECT_NEAR(t.metrics.axis[a].psi, psi, 0.005 * psi + 1e-6) << name;
      EXPECT_NEAR(t.delay[a].delay_s * 1e3, tau_ms, 1.0) << name;
      ++axes;
    }
    EXPECT_EQ(axes, 6) << py.out;
  }
}

TEST(AnalyzeRun, TruncatedLastLineAndStrayNotesAnalyseWithWarnings) {
  const auto dir = scratchDir("run_truncated");
  writeRun(dir);
  std::size_t head_lines = 0;
  {
    std::ifstream in(dir / "head_pose.csv");
    for (std::string l; std::getline(in, l);) ++head_lines;
  }
  { std::ofstream(dir / "head_pose.csv", std::ios::app) << "10999000000,1.5,2"; }  // SIGKILL
  { std::ofstream(dir / "frames.csv", std::ios::app) << "1201,2,3,4,5,6,1,0,0,0,1.2,2.3,3.4,1"; }
  writeFile(dir, "notes.txt", "operator wore glasses\n");
  const auto r = runPeriscope("analyze " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find((dir / "head_pose.csv").string() + ":" + std::to_string(head_lines + 1) +
                       ": the last line is incomplete"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find((dir / "frames.csv").string() + ":1202: the last line is incomplete"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("notes.txt is not a telemetry stream"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(median of 6 reliable axes)"), std::string::npos) << r.out;
  const std::string md = slurp(dir / "report" / "report.md");
  EXPECT_NE(md.find("Warning: " + (dir / "head_pose.csv").string()), std::string::npos) << md;

  // A thesis log cut off mid-number is read up to its last whole line; a torn line elsewhere is
  // still an error.
  const auto cut = writeFile(dir, "cut.txt", "0 1 2 3 0 0 0\n0.1 1 2 3 0 0 0\n0.2 1 2");
  auto log = readThesisLog(cut);
  ASSERT_TRUE(log.ok()) << log.error().message;
  EXPECT_EQ(log->poses.size(), 2u);
  ASSERT_EQ(log->warnings.size(), 1u);
  EXPECT_NE(log->warnings[0].find(cut.string() + ":3: the last line is incomplete"),
            std::string::npos);
  const auto torn = writeFile(dir, "torn.txt", "0 1 2 3 0 0 0\n0.1 1 2\n0.2 1 2 3 0 0 0\n");
  EXPECT_FALSE(readThesisLog(torn).ok());
}

TEST(AnalyzeRun, RelativePathsWorkAndTheReportLandsWhereAsked) {
  const auto dir = scratchDir("relative");
  writeRun(dir / "runs" / "latest");
  auto r =
      test::runCommand("cd " + dir.string() + " && " + PERISCOPE_EXE + " analyze runs/latest && " +
                       PERISCOPE_EXE + " analyze runs/latest -o out/rel --plot-format png");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const fs::path& report : {dir / "runs" / "latest" / "report", dir / "out" / "rel"}) {
    EXPECT_TRUE(fs::exists(report / "report.html")) << report;
    EXPECT_TRUE(fs::exists(report / "report.md")) << report;
    std::size_t plots = 0;
    for (const auto& e : fs::directory_iterator(report / "plots"))
      if (e.path().extension() == ".svg" || e.path().extension() == ".png") ++plots;
    EXPECT_EQ(plots, 8u) << report;
    for (const auto& e : fs::directory_iterator(report))
      EXPECT_EQ(e.path().filename().string().rfind(".report-partial", 0), std::string::npos);
  }
}

TEST(AnalyzeRun, AudioReportsTheMeasuredLatencyAndLabelsTheConfiguredBuffering) {
  const auto dir = scratchDir("audio_measured");
  const std::string header =
      "time_ns,fill_frames,ratio,underrun_count,overrun_count,configured_buffering_ms,"
      "peak_left_db,peak_right_db,measured_latency_ms\n";
  writeFile(dir, "audio.csv",
            header + "1,0,1,0,0,2.667,-6,-6,1.333\n2,0,1,1,0,2.667,-6,-6,1.333\n");
  const std::vector<fs::path> inputs = {dir};
  auto r = analyzeInputs(inputs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->audio_latency.has_value());
  EXPECT_DOUBLE_EQ(r->audio_latency->p50, 1.333);
  ASSERT_TRUE(r->audio_buffering.has_value());
  EXPECT_DOUBLE_EQ(r->audio_buffering->p50, 2.667);
  EXPECT_EQ(r->audio_underruns, 1);
  const std::string md = buildReportDocument(*r, {}, {}).markdown();
  EXPECT_NE(md.find("audio latency (measured)"), std::string::npos) << md;
  EXPECT_NE(md.find("audio configured buffering"), std::string::npos) << md;

  // Nothing measured: no latency claimed, the buffering labelled as configured.
  writeFile(dir, "audio.csv", header + "1,0,1,0,0,2.667,-6,-6,nan\n");
  r = analyzeInputs(inputs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->audio_latency.has_value());
  EXPECT_NE(buildReportDocument(*r, {}, {}).markdown().find("No measured audio latency"),
            std::string::npos);
  // An older log: read, with a note on what its single figure means.
  writeFile(dir, "audio.csv",
            "time_ns,fill_frames,ratio,underrun_count,overrun_count,latency_ms,peak_left_db,"
            "peak_right_db\n1,0,1,0,0,2.667,-6,-6\n");
  r = analyzeInputs(inputs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->audio_latency.has_value());
  ASSERT_EQ(r->notes.size(), 1u);
  EXPECT_NE(r->notes[0].find("older audio log"), std::string::npos);
}

// A correlation can never exceed 1: the threshold a short run must meet stays below it, and a
// short run that fails it is told how long a run must be — and a run that long passes.
TEST(Delay, ShortRunsAreToldHowLongTheyNeedToBe) {
  for (double n_eff : {3.5, 4.3, 5.0, 9.0, 100.0})
    EXPECT_LT(significantCorrelation(n_eff, 3.0), 1.0);
  EXPECT_EQ(significantCorrelation(2.5, 3.0), 1.0);
  EXPECT_NEAR(samplesForSignificance(significantCorrelation(20.0, 3.0), 3.0), 20.0, 1e-6);

  // Two-tone head motion, the follower 60 ms late, each with its own slow sensor noise.
  auto signals = [](double seconds, std::vector<double>& a, std::vector<double>& b) {
    a.clear();
    b.clear();
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.44);
    double na = 0.0, nb = 0.0;
    for (int i = 0; i < static_cast<int>(seconds * 250); ++i) {
      const double t = i / 250.0;
      auto head = [](double u) {
        return std::sin(2 * core::kPi * 0.21 * u) + 0.5 * std::sin(2 * core::kPi * 0.47 * u + 1);
      };
      na += 0.05 * (noise(rng) - na);
      nb += 0.05 * (noise(rng) - nb);
      a.push_back(head(t) + na);
      b.push_back(head(t - 0.06) + nb);
    }
  };
  std::vector<double> a, b;
  signals(2.0, a, b);
  const DelayEstimate short_run = estimateDelay(a, b, 0.004);
  ASSERT_FALSE(short_run.reliable);
  EXPECT_NE(short_run.reason.find("the run is too short"), std::string::npos) << short_run.reason;
  EXPECT_GT(short_run.peak_correlation, short_run.significant_r - 0.1);
  EXPECT_LT(short_run.significant_r, 1.0);
  ASSERT_GT(short_run.needed_duration_s, 2.0) << short_run.reason;
  ASSERT_LT(short_run.needed_duration_s, 10.0) << short_run.reason;
  for (double factor : {1.5, 2.0, 3.0}) {
    signals(factor * short_run.needed_duration_s, a, b);
    const DelayEstimate longer = estimateDelay(a, b, 0.004);
    EXPECT_TRUE(longer.reliable) << factor << ": " << longer.reason;
    EXPECT_NEAR(longer.delay_s, 0.06, 0.025) << factor;
  }
}

// A pair with no τ because the run was short says so, with the length it needs.
TEST(Report, AShortRunIsCalledTooShortWithTheLengthItNeeds) {
  AnalysisResults results;
  TrackingResult t;
  t.title = "head vs robot (head_pose → robot_state)";
  t.metrics.duration_s = 3.0;
  for (auto& d : t.delay) {
    d.reason = "the run is too short for a significant delay: ...";
    d.needed_duration_s = 11.2;
  }
  t.delay[0].needed_duration_s = 0.0;  // failed for another reason
  results.tracking.push_back(t);
  const std::string md = buildReportDocument(results, {}, {}).markdown();
  EXPECT_NE(md.find("the run is too short: 3.0 s of this motion"), std::string::npos) << md;
  EXPECT_NE(md.find("a run of about 12 s of similar motion is needed"), std::string::npos) << md;
  EXPECT_EQ(md.find("do not correlate well enough"), std::string::npos) << md;
}

TEST(Report, MissingGnuplotIsAClearError) {
  const auto dir = scratchDir("no_gnuplot");
  writeRun(dir);
  const std::vector<fs::path> inputs = {dir};
  auto results = analyzeInputs(inputs);
  ASSERT_TRUE(results.ok()) << results.error().message;
  ::setenv("PERISCOPE_GNUPLOT", "/nonexistent/gnuplot", 1);
  auto written = writeReport(*results, dir / "report");
  ::unsetenv("PERISCOPE_GNUPLOT");
  ASSERT_FALSE(written.ok());
  EXPECT_NE(written.error().message.find("install gnuplot-nox"), std::string::npos)
      << written.error().message;
  EXPECT_FALSE(fs::exists(dir / "report")) << "a failed report leaves nothing behind";

  // An earlier report survives a failed one whole.
  ASSERT_TRUE(writeReport(*results, dir / "report").ok());
  const std::string before = slurp(dir / "report" / "report.md");
  std::size_t plots_before = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "report" / "plots"))
    ++plots_before;
  ::setenv("PERISCOPE_GNUPLOT", "/bin/false", 1);
  written = writeReport(*results, dir / "report");
  ::unsetenv("PERISCOPE_GNUPLOT");
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(slurp(dir / "report" / "report.md"), before);
  std::size_t plots_after = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "report" / "plots"))
    ++plots_after;
  EXPECT_EQ(plots_after, plots_before);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "report")) ++entries;
  EXPECT_EQ(entries, 3u) << "report.md, report.html, plots/ and no staging folder";
}

// The README's first steps, in a fresh folder with nothing but relative paths.
TEST(AnalyzeCommand, AHeadlessRunThenAnalyzeRunsLatestInAFreshRelativeDirectory) {
  const auto dir = scratchDir("fresh");
  const auto r = test::runCommand("cd " + dir.string() + " && " + PERISCOPE_EXE +
                                  " run --headless --seconds 8 --engage --no-audio && " +
                                  PERISCOPE_EXE + " analyze runs/latest");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const fs::path report = dir / "runs" / "latest" / "report";
  EXPECT_TRUE(fs::exists(report / "report.html")) << r.out;
  std::size_t svgs = 0;
  for (const auto& e : fs::directory_iterator(report / "plots"))
    if (e.path().extension() == ".svg") {
      expectValidSvg(e.path());
      ++svgs;
    }
  EXPECT_GE(svgs, 4u) << r.out;
}

}  // namespace
}  // namespace periscope::analysis
