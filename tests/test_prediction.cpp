// tests/test_prediction.cpp — head-motion corpus, pose predictor, and `periscope predict`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tracking/head_motion_corpus.h"
#include "tracking/pose_log.h"
#include "tracking/pose_predictor.h"
#include "tracking/prediction_eval.h"
#include "test_support.h"

namespace periscope::tracking {
namespace {

using core::degToRad;
using core::radToDeg;

// The defaults were chosen on corpus seeds 1–4 (docs/prediction.md); they are judged here on
// seeds they never saw.
constexpr std::uint64_t kLastTuningSeed = 4;
constexpr std::uint64_t kJudgingSeed = 5;

// The lowest peak speed of any swing (a stretch of one yaw direction longer than 100 ms).
double slowestSwingPeakDegS(const HeadMotionTrace& trace) {
  double slowest = 1e9, peak = 0.0;
  core::TimestampNs swing_start = trace.samples().front().measured.time_ns;
  bool positive = trace.samples().front().gyro_rad_s.z() > 0.0;
  for (const auto& s : trace.samples()) {
    if ((s.gyro_rad_s.z() > 0.0) != positive) {
      if (s.measured.time_ns - swing_start > 100'000'000) slowest = std::min(slowest, peak);
      positive = !positive;
      peak = 0.0;
      swing_start = s.measured.time_ns;
    }
    peak = std::max(peak, radToDeg(s.gyro_rad_s.norm()));
  }
  return slowest;
}

double peakSpeedDegS(const HeadMotionTrace& trace) {
  double peak = 0.0;
  for (const auto& s : trace.samples()) peak = std::max(peak, radToDeg(s.gyro_rad_s.norm()));
  return peak;
}

TEST(HeadMotionCorpus, IsSeededAndHasTheClaimedMotion) {
  const HeadMotionTrace a({.motion = MotionClass::kTurns, .seed = 5});
  const HeadMotionTrace b({.motion = MotionClass::kTurns, .seed = 5});
  const HeadMotionTrace c({.motion = MotionClass::kTurns, .seed = 6});
  ASSERT_EQ(a.samples().size(), 10'000u);  // 20 s at 500 Hz
  EXPECT_EQ(a.samples()[777].measured.orientation.coeffs(),
            b.samples()[777].measured.orientation.coeffs());
  EXPECT_NE(a.samples()[777].measured.orientation.coeffs(),
            c.samples()[777].measured.orientation.coeffs());
  // The truth does not depend on the sampling rate.
  const HeadMotionTrace fast_rate({.motion = MotionClass::kTurns, .seed = 5, .rate_hz = 1000});
  EXPECT_EQ(fast_rate.samples().size(), 20'000u);
  EXPECT_LT(core::angularDistanceRad(a.truth(3'000'000'000).orientation,
                                     fast_rate.truth(3'000'000'000).orientation),
            1e-12);

  for (std::uint64_t seed : {1, 2, 3}) {
    const double natural = peakSpeedDegS(
        HeadMotionTrace({.motion = MotionClass::kNatural, .seed = seed, .gyro_noise_deg_s = 0}));
    const double fast = peakSpeedDegS(
        HeadMotionTrace({.motion = MotionClass::kFast, .seed = seed, .gyro_noise_deg_s = 0}));
    const double turns = peakSpeedDegS(
        HeadMotionTrace({.motion = MotionClass::kTurns, .seed = seed, .gyro_noise_deg_s = 0}));
    const double tremor = peakSpeedDegS(
        HeadMotionTrace({.motion = MotionClass::kTremor, .seed = seed, .gyro_noise_deg_s = 0}));
    EXPECT_LT(natural, 250.0) << seed;
    EXPECT_GT(fast, 300.0) << seed;
    EXPECT_GE(slowestSwingPeakDegS(HeadMotionTrace(
                  {.motion = MotionClass::kFast, .seed = seed, .gyro_noise_deg_s = 0})),
              300.0)
        << seed;
    EXPECT_GT(turns, 300.0) << seed;
    EXPECT_LT(turns, 700.0) << seed;
    EXPECT_LT(tremor, 100.0) << seed;
  }

  // Measured minus truth is the configured noise (per axis, 1 sigma: √3 σ as an angle).
  const HeadMotionTrace noisy({.motion = MotionClass::kNatural, .seed = 3, .noise_deg = 0.02});
  double sum_sq = 0.0;
  for (const auto& s : noisy.samples()) {
    const double e = radToDeg(core::angularDistanceRad(
        s.measured.orientation, noisy.truth(s.measured.time_ns).orientation));
    sum_sq += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum_sq / static_cast<double>(noisy.samples().size())),
              0.02 * std::sqrt(3.0), 0.002);
}

TEST(NaivePredictor, ExtrapolatesTheTenMillisecondDifference) {
  NaivePredictor naive;
  const double w = degToRad(100);
  for (int i = 0; i <= 20; ++i) {
    core::Pose p;
    p.time_ns = i * 2'000'000;
    // Constant velocity, with one outlier 4 ms back that a 10 ms difference does not use.
    p.orientation = Eigen::AngleAxisd(w * core::nsToS(p.time_ns) + (i == 18 ? 0.1 : 0.0),
                                      Eigen::Vector3d::UnitZ());
    naive.addSample(p);
  }
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(w * 0.08, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(core::angularDistanceRad(naive.predictAt(80'000'000).orientation, truth), 1e-9);
}

TEST(PosePredictor, KalmanPredictsConstantVelocityAndAcceleration) {
  for (double accel_deg_s2 : {0.0, 1000.0}) {
    PosePredictor kalman({});
    PosePredictor velocity_only({.model = PredictionModel::kConstantVelocity});
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, -0.2).normalized();
    const auto angle = [&](double t) {
      return degToRad(200) * t + 0.5 * degToRad(accel_deg_s2) * t * t;
    };
    for (int i = 0; i <= 250; ++i) {
      core::Pose p;
      p.time_ns = i * 2'000'000;
      p.orientation = Eigen::AngleAxisd(angle(core::nsToS(p.time_ns)), axis);
      ASSERT_TRUE(kalman.addSample(p));
      velocity_only.addSample(p);
    }
    const Eigen::Quaterniond truth(Eigen::AngleAxisd(angle(0.54), axis));
    const double kalman_err = core::angularDistanceRad(kalman.predict()->orientation, truth);
    const double cv_err = core::angularDistanceRad(velocity_only.predict()->orientation, truth);
    if (accel_deg_s2 == 0.0) {
      EXPECT_LT(radToDeg(kalman_err), 1e-4);
      EXPECT_NEAR((kalman.angularVelocityRadS() - degToRad(200) * axis).norm(), 0.0, 1e-5);
    } else {
      EXPECT_LT(kalman_err, 0.2 * cv_err) << radToDeg(kalman_err) << " vs " << radToDeg(cv_err);
    }
  }
}

TEST(PosePredictor, RestartsAfterATrackingGap) {
  PosePredictor pred({});
  core::Pose p;
  for (int i = 0; i <= 100; ++i) {
    p.time_ns = i * 2'000'000;
    p.orientation =
        Eigen::AngleAxisd(degToRad(300) * core::nsToS(p.time_ns), Eigen::Vector3d::UnitY());
    pred.addSample(p);
  }
  // A second later the head is somewhere else and still: the old velocity must not carry on.
  p.time_ns = 1'200'000'000;
  p.orientation = Eigen::AngleAxisd(degToRad(-20), Eigen::Vector3d::UnitX());
  pred.addSample(p);
  p.time_ns += 2'000'000;
  pred.addSample(p);
  EXPECT_LT(radToDeg(core::angularDistanceRad(pred.predict()->orientation, p.orientation)), 1.0);
}

TEST(PosePredictor, GyroAngularVelocityDoesNotHurtAndHelpsFastMotion) {
  const HeadMotionTrace fast({.motion = MotionClass::kFast, .seed = kJudgingSeed});
  const auto without = evaluatePrediction(PredictionConfig{}, fast, {40.0}, false);
  const auto with = evaluatePrediction(PredictionConfig{}, fast, {40.0}, true);
  EXPECT_LT(with[0].predictor.rms_deg, without[0].predictor.rms_deg);
}

// The rule the defaults must keep on motion they were not tuned on: in every class, at both
// tracker rates, across the realistic sensor noise range and at every horizon, RMS no worse
// than the naive baseline's and max no worse than 1.2× its max; and the absolute goals at
// 40 ms with 0.01° noise. One case per judging seed (the sweep in docs/prediction.md covers
// seeds 5–64).
class DefaultsOnUnseenSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(DefaultsOnUnseenSeeds, BeatNaiveInEveryClassRateNoiseAndHorizon) {
  const std::uint64_t seed = GetParam();
  ASSERT_GT(seed, kLastTuningSeed);
  const std::vector<double> horizons{20.0, 40.0, 95.0};
  for (double rate_hz : {500.0, 1000.0}) {
    for (double noise_deg : {0.005, 0.01, 0.02}) {
      for (MotionClass motion : kMotionClasses) {
        const HeadMotionTrace trace(
            {.motion = motion, .seed = seed, .rate_hz = rate_hz, .noise_deg = noise_deg});
        const auto scores = evaluatePrediction(PredictionConfig{}, trace, horizons);
        for (const auto& s : scores) {
          SCOPED_TRACE(std::string(motionClassName(motion)) + " at " + std::to_string(rate_hz) +
                       " Hz, noise " + std::to_string(noise_deg) + "°, " +
                       std::to_string(s.horizon_ms) + " ms");
          EXPECT_GT(s.predictor.count, 9'000u);
          EXPECT_LE(s.predictor.rms_deg, s.naive.rms_deg);
          EXPECT_LE(s.predictor.max_deg, 1.2 * s.naive.max_deg);
        }
        if (noise_deg == 0.01 && motion == MotionClass::kNatural) {
          EXPECT_LE(scores[1].predictor.rms_deg, 0.12) << rate_hz;
        }
        if (noise_deg == 0.01 && motion == MotionClass::kFast) {
          EXPECT_LE(scores[1].predictor.rms_deg, 2.0) << rate_hz;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(PosePredictor, DefaultsOnUnseenSeeds, ::testing::Values(5, 6, 7),
                         [](const auto& info) { return "seed" + std::to_string(info.param); });

// The smooth filter alone (the previous default) lags noisy tremor and loses to the naive
// baseline there; blending in the fast filter and the finite difference by recent error fixes
// that without giving up natural motion.
TEST(PosePredictor, BlendHoldsWhereTheSmoothFilterAloneLags) {
  PredictionConfig smooth_only;
  smooth_only.fast_jerk_density_deg2_s5 = 0.0;
  smooth_only.blend_finite_difference = false;
  // Worst ratio to naive over the classes, at 20 ms with the noisiest sensor.
  auto worst = [](const PredictionConfig& config) {
    double ratio = 0.0;
    for (MotionClass motion : {MotionClass::kNatural, MotionClass::kTremor}) {
      const HeadMotionTrace trace({.motion = motion, .seed = 3, .noise_deg = 0.02});
      const auto s = evaluatePrediction(config, trace, {20.0})[0];
      ratio = std::max(ratio, s.predictor.rms_deg / s.naive.rms_deg);
    }
    return ratio;
  };
  const double blended = worst(PredictionConfig{});
  EXPECT_LT(blended, 1.0);
  EXPECT_GT(worst(smooth_only), 1.1);  // tremor: the smooth filter lags
  EXPECT_LT(blended, 0.95 * worst(smooth_only));
}

// A source faster than the scoring ring is sized for (2.5 kHz) is scored on every few samples
// rather than overrunning the ring; the blend keeps working there.
TEST(PosePredictor, BlendKeepsScoringAtFiveKilohertz) {
  for (MotionClass motion : {MotionClass::kNatural, MotionClass::kTremor}) {
    const HeadMotionTrace trace(
        {.motion = motion, .seed = 6, .rate_hz = 5000, .noise_deg = 0.02, .duration_s = 3});
    for (const auto& s : evaluatePrediction(PredictionConfig{}, trace, {20.0, 40.0, 95.0})) {
      SCOPED_TRACE(std::string(motionClassName(motion)) + " " + std::to_string(s.horizon_ms));
      EXPECT_LE(s.predictor.rms_deg, s.naive.rms_deg);
    }
  }
}

TEST(PoseLog, StrictParsingRejectsANonUnitQuaternionNamingTheLine) {
  const std::string text = poseLogHeader() + "0,0,0,0,1,0,0,0\n" + "1000000,0,0,0,0.9,0,0,0\n";
  EXPECT_TRUE(parsePoseLog(text, "f.csv").ok());  // replay renormalises
  const auto strict = parsePoseLog(text, "f.csv", 1e-3);
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.error().message.find("f.csv line 3: quaternion is not unit (norm 0.9)"),
            std::string::npos)
      << strict.error().message;
}

// ---------------------------------------------------------------- periscope predict

class PredictCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("periscope_predict_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }
  std::string goodLog() {
    const HeadMotionTrace trace({.motion = MotionClass::kNatural, .seed = 4, .duration_s = 3});
    std::string text = poseLogHeader();
    for (const auto& s : trace.samples()) text += poseLogRow(s.measured);
    return text;
  }
  std::filesystem::path dir_;
};

TEST_F(PredictCli, PrintsNaiveDefaultAndConfiguredPerHorizon) {
  const std::string log = write("natural.csv", goodLog());
  auto r = test::runPeriscope("predict --log " + log);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("1500 samples"), std::string::npos) << r.out;
  for (const char* h : {"      20.0", "      40.0", "      95.0"})
    EXPECT_NE(r.out.find(h), std::string::npos) << r.out;
  auto custom = test::runPeriscope("--set prediction.model=constant_velocity predict --log " + log +
                                   " --horizon-ms 10,30");
  ASSERT_EQ(custom.exit_code, 0) << custom.out;
  EXPECT_NE(custom.out.find("model = constant_velocity (with --set)"), std::string::npos)
      << custom.out;
  EXPECT_NE(custom.out.find("      30.0"), std::string::npos) << custom.out;
  EXPECT_EQ(custom.out.find("      95.0"), std::string::npos) << custom.out;
}

TEST_F(PredictCli, BadInputNamesTheFileAndLineAndFails) {
  const std::string good = goodLog();
  const std::string header = poseLogHeader();
  auto expectFailure = [](const std::string& args, const std::string& want) {
    auto r = test::runPeriscope(args);
    EXPECT_NE(r.exit_code, 0) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(want), std::string::npos) << args << "\n" << r.out;
  };
  const std::string missing = (dir_ / "missing.csv").string();
  expectFailure("predict --log " + missing, missing);
  const std::string backwards =
      write("backwards.csv", header + "2000000,0,0,0,1,0,0,0\n1000000,0,0,0,1,0,0,0\n");
  expectFailure("predict --log " + backwards, backwards + " line 3: time does not increase");
  const std::string nan = write("nan.csv", header + "0,0,0,0,1,0,0,0\n1000000,0,0,0,nan,0,0,0\n");
  expectFailure("predict --log " + nan, nan + " line 3: field 5 ('nan') is not a finite number");
  const std::string skewed =
      write("skewed.csv", header + "0,0,0,0,1,0,0,0\n1000000,0,0,0,0.5,0.5,0,0\n");
  expectFailure("predict --log " + skewed, skewed + " line 3: quaternion is not unit");
  const std::string thesis = write("thesis.txt", "0 0 0 0 1 0 0 0\n0.002 0 0 0 2 0 0 0\n");
  expectFailure("predict --log " + thesis, thesis + " line 2: quaternion is not unit");
  const std::string short_log = write("short.csv", header + "0,0,0,0,1,0,0,0\n");
  expectFailure("predict --log " + short_log, "need more than");
  const std::string good_log = write("good.csv", good);
  expectFailure("predict --log " + good_log + " --horizon-ms 20,x", "horizon-ms");
  expectFailure("--set prediction.model=magic predict --log " + good_log, "prediction.model");
}

}  // namespace
}  // namespace periscope::tracking
