// tests/test_prediction.cpp — head-motion corpus, pose predictor, and `periscope predict`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "test_support.h"
#include "tracking/head_motion_corpus.h"
#include "tracking/pose_log.h"
#include "tracking/pose_predictor.h"
#include "tracking/prediction_eval.h"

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

// ---------------------------------------------------------------- real pose streams

// A head turning at `speed_deg_s` about a tilted axis, sampled like an application log: about
// 60 Hz with 13–21 ms between samples (seeded), as the MMSys'18 traces are.
struct RealLikeStream {
  double speed_deg_s = 200.0;
  Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1.0, 0.1).normalized();
  Eigen::Quaterniond at(core::TimestampNs t) const {
    return Eigen::Quaterniond(Eigen::AngleAxisd(
        degToRad(speed_deg_s) * core::nsToS(t) + 0.3 * std::sin(3.0 * core::nsToS(t)), axis));
  }
  std::vector<core::Pose> samples(int n, std::uint32_t seed = 7) const {
    std::vector<core::Pose> out;
    std::uint32_t state = seed;
    core::TimestampNs t = 0;
    for (int i = 0; i < n; ++i) {
      state = state * 1664525u + 1013904223u;
      t += 13'000'000 + static_cast<core::TimestampNs>(state >> 8) % 8'000'000;
      core::Pose p;
      p.time_ns = t;
      p.orientation = at(t);
      out.push_back(p);
    }
    return out;
  }
};

double predictionGapDeg(const PosePredictor& a, const PosePredictor& b, core::TimestampNs t) {
  return radToDeg(
      core::angularDistanceRad(a.predictAt(t)->orientation, b.predictAt(t)->orientation));
}

TEST(PosePredictor, TakesQAndMinusQAsTheSameOrientation) {
  for (const PredictionModel model :
       {PredictionModel::kKalman, PredictionModel::kConstantVelocity}) {
    PosePredictor plain({.model = model}), flipped({.model = model});
    double worst_deg = 0.0;
    const auto samples = RealLikeStream{}.samples(300);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      core::Pose p = samples[i];
      plain.addSample(p);
      if (i % 3 != 0) p.orientation.coeffs() = -p.orientation.coeffs();  // as logs hand them
      flipped.addSample(p);
      worst_deg = std::max(worst_deg, predictionGapDeg(plain, flipped, p.time_ns + 40'000'000));
    }
    EXPECT_LT(worst_deg, 1e-6) << core::enumName(kPredictionModelNames, model);
  }
}

TEST(PosePredictor, IgnoresStaleRepeatsOfThePreviousPose) {
  // Every fifth frame resends the previous pose with a new time (1160 of 16053 samples in one
  // real trace did): with ignore_repeated_poses on, no news, so the prediction must be what it
  // is without those frames. (Off, the default, a repeat is taken as the stream's word.)
  PosePredictor clean({.ignore_repeated_poses = true}), stale({.ignore_repeated_poses = true});
  PosePredictor by_default({});
  const auto samples = RealLikeStream{}.samples(400);
  double worst_deg = 0.0;
  std::size_t repeats = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (i % 5 == 0) {
      core::Pose repeat = samples[i - 1];
      repeat.time_ns = samples[i].time_ns;
      stale.addSample(repeat);
      EXPECT_TRUE(by_default.addSample(repeat));
      ++repeats;
      worst_deg = std::max(worst_deg, predictionGapDeg(clean, stale, repeat.time_ns + 40'000'000));
      continue;
    }
    clean.addSample(samples[i]);
    stale.addSample(samples[i]);
    by_default.addSample(samples[i]);
    worst_deg =
        std::max(worst_deg, predictionGapDeg(clean, stale, samples[i].time_ns + 40'000'000));
  }
  EXPECT_LT(worst_deg, 1e-6);
  EXPECT_EQ(stale.repeatCount(), repeats);
  EXPECT_EQ(by_default.repeatCount(), 0u);
  // A pose that stays put for longer than a tracker goes without news (0.1 s) is taken: of 20
  // frames 16 ms apart, the ones at 112 and 224 ms.
  core::Pose still = samples.back();
  int taken = 0;
  for (int k = 1; k <= 20; ++k) {
    still.time_ns += 16'000'000;
    taken += stale.addSample(still) ? 1 : 0;
  }
  EXPECT_EQ(taken, 2);
}

TEST(PosePredictor, FollowsIrregularTimingRateChangesAndBunchedSamples) {
  // 1 kHz, then an application log's ~60 Hz, then pairs of samples 1 ms apart (a compositor
  // that located twice in one frame): the prediction follows the measured times throughout.
  const RealLikeStream stream;
  PosePredictor pred({});
  core::TimestampNs t = 0;
  double worst_deg = 0.0;
  const auto feed = [&](core::DurationNs step_ns, int n, bool score) {
    for (int i = 0; i < n; ++i) {
      t += step_ns + (i % 2 == 0 ? 0 : step_ns / 3);
      core::Pose p;
      p.time_ns = t;
      p.orientation = stream.at(t);
      pred.addSample(p);
      if (score)
        worst_deg =
            std::max(worst_deg,
                     radToDeg(core::angularDistanceRad(pred.predictAt(t + 40'000'000)->orientation,
                                                       stream.at(t + 40'000'000))));
    }
  };
  feed(1'000'000, 1000, false);
  feed(1'000'000, 200, true);
  for (int k = 0; k < 60; ++k) {
    feed(16'000'000, 1, true);
    feed(1'000'000, 1, true);
  }
  feed(17'000'000, 120, true);
  EXPECT_LT(worst_deg, 0.5);
}

TEST(PosePredictor, DropsAndCountsTrackingGlitches) {
  const RealLikeStream stream;
  const auto samples = stream.samples(400);
  PosePredictor pred({});
  double worst_deg = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    core::Pose p = samples[i];
    // One sample 60° off (a real trace had a step of 6312 °/s): no head turns that fast.
    if (i == 200)
      p.orientation = Eigen::AngleAxisd(degToRad(60), Eigen::Vector3d::UnitX()) * p.orientation;
    pred.addSample(p);
    if (i >= 200 && i < 220)
      worst_deg = std::max(worst_deg, radToDeg(core::angularDistanceRad(
                                          pred.predictAt(p.time_ns + 40'000'000)->orientation,
                                          stream.at(p.time_ns + 40'000'000))));
  }
  EXPECT_EQ(pred.glitchCount(), 1u);
  EXPECT_LT(worst_deg, 1.0);
  // A jump that stays (the tracker re-localised) is followed after glitch_restart_ms.
  core::Pose p = samples.back();
  const Eigen::Quaterniond moved(Eigen::AngleAxisd(degToRad(90), Eigen::Vector3d::UnitZ()));
  for (int k = 0; k < 30; ++k) {
    p.time_ns += 16'000'000;
    p.orientation = moved;
    pred.addSample(p);
  }
  EXPECT_GT(pred.glitchCount(), 1u);
  EXPECT_LT(radToDeg(core::angularDistanceRad(pred.predict()->orientation, moved)), 1.0);
  // Off, every step is taken.
  PosePredictor taking_all({.max_head_speed_deg_s = 0.0});
  for (const auto& s : samples) taking_all.addSample(s);
  EXPECT_EQ(taking_all.glitchCount(), 0u);
}

// A stream on which the plain finite difference is the best forecast there is: ~59 Hz, and
// between samples the head turns at a constant rate that then jumps at random (a random walk
// of the angular velocity, 120 deg/s per step, pulled back toward rest). The last interval's
// rate is the best guess of the next one's, which is exactly what naive extrapolates; any
// smoothing lags. Scored against the log itself, as `periscope predict` scores.
std::vector<HorizonErrors> scoreRateJumps(const PredictionConfig& config, std::uint32_t seed) {
  PoseLog log;
  std::uint32_t state = seed;
  const auto uniform = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / static_cast<double>(1u << 24) - 0.5;
  };
  Eigen::Vector3d omega_deg_s = Eigen::Vector3d::Zero();
  core::Pose p;
  for (int i = 0; i < 59 * 60; ++i) {
    const double dt_s = 0.0169 + 0.006 * uniform();
    omega_deg_s = 0.9 * omega_deg_s + 240.0 * Eigen::Vector3d(uniform(), uniform(), uniform());
    p.time_ns += core::sToNs(dt_s);
    p.orientation = core::fromRotationVector(core::degToRad(dt_s) * omega_deg_s) * p.orientation;
    log.samples.push_back(p);
  }
  const auto truth = [&log](core::TimestampNs t) -> std::optional<core::Pose> {
    if (t > log.endNs()) return std::nullopt;
    return samplePoseLog(log, t);
  };
  return evaluatePrediction(config, log.samples, nullptr, truth, {20.0, 40.0, 95.0});
}

TEST(PosePredictor, ShrinksTowardNaiveWhereTheBlendPredictsWorse) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    PredictionConfig unshrunk;  // the blend as it was before it scored itself
    unshrunk.shrink_window_ms = 0.0;
    const auto before = scoreRateJumps(unshrunk, seed);
    const auto after = scoreRateJumps({}, seed);
    for (std::size_t k = 0; k < after.size(); ++k) {
      const auto& naive = after[k].naive;
      SCOPED_TRACE(::testing::Message()
                   << "seed " << seed << ", " << after[k].horizon_ms << " ms: naive RMS "
                   << naive.rms_deg << ", blend " << before[k].predictor.rms_deg << ", shrunk "
                   << after[k].predictor.rms_deg);
      // The stream does what it is for: the blend alone loses to naive (1.05–1.06×).
      EXPECT_GT(before[k].predictor.rms_deg, 1.03 * naive.rms_deg);
      // Scoring itself, the predictor falls back to naive (measured ≤ 1.0005×).
      EXPECT_LE(after[k].predictor.rms_deg, 1.002 * naive.rms_deg);
      EXPECT_LE(after[k].predictor.max_deg, 1.2 * naive.max_deg);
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

TEST_F(PredictCli, ResamplesToRateHzAndPrintsTheShareWorseThanNaive) {
  const std::string log = write("natural.csv", goodLog());
  auto native = test::runPeriscope("predict --log " + log);
  ASSERT_EQ(native.exit_code, 0) << native.out;
  EXPECT_NE(native.out.find("default_worse"), std::string::npos) << native.out;
  EXPECT_EQ(native.out.find("resampled"), std::string::npos) << native.out;
  // 3 s at 60 Hz, slerped between the 500 Hz keys.
  auto slow = test::runPeriscope("predict --log " + log + " --rate-hz 60");
  ASSERT_EQ(slow.exit_code, 0) << slow.out;
  EXPECT_NE(slow.out.find(" samples over 3.0 s (60 Hz mean, resampled by slerp)"),
            std::string::npos)
      << slow.out;
  // Each horizon's row ends in the share, a percentage.
  std::size_t shares = 0;
  for (std::size_t at = slow.out.find("%\n"); at != std::string::npos;
       at = slow.out.find("%\n", at + 1))
    ++shares;
  EXPECT_EQ(shares, 3u) << slow.out;
  EXPECT_NE(slow.out.find("samples treated as glitches: default 0, configured 0"),
            std::string::npos)
      << slow.out;
  auto bad = test::runPeriscope("predict --log " + log + " --rate-hz 0");
  EXPECT_NE(bad.exit_code, 0) << bad.out;
  EXPECT_NE(bad.out.find("rate-hz"), std::string::npos) << bad.out;
}

TEST_F(PredictCli, CountsTheSamplesTreatedAsGlitches) {
  // The natural trace with one sample thrown 90° off (a tracking glitch).
  const HeadMotionTrace trace({.motion = MotionClass::kNatural, .seed = 4, .duration_s = 3});
  std::string text = poseLogHeader();
  for (std::size_t i = 0; i < trace.samples().size(); ++i) {
    core::Pose p = trace.samples()[i].measured;
    if (i == 900)
      p.orientation = Eigen::AngleAxisd(degToRad(90), Eigen::Vector3d::UnitY()) * p.orientation;
    text += poseLogRow(p);
  }
  const std::string log = write("glitch.csv", text);
  auto r = test::runPeriscope("--set prediction.max_head_speed_deg_s=0 predict --log " + log);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("samples treated as glitches: default 1, configured 0"), std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace periscope::tracking
