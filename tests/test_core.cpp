// tests/test_core.cpp — clock, pose conversions, config validation, telemetry, bounded queue,
// latest value, pose history, back end loading, frame mailbox.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "core/bounded_queue.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/pose.h"
#include "core/telemetry.h"
#include "core/telemetry_config.h"
#include "test_support.h"

extern char** environ;

namespace periscope::core {
namespace {

// A path for a folder the code under test creates (it does not exist yet).
std::filesystem::path freshDir(const std::string& name) {
  auto dir = test::tempFile(name);
  std::filesystem::remove_all(dir);
  return dir;
}

std::vector<std::vector<std::string>> readCsv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// ---------------------------------------------------------------- clock

TEST(Clock, IsMonotonicAndNanosecond) {
  const TimestampNs a = Clock::nowNs();
  const TimestampNs b = Clock::nowNs();
  EXPECT_LE(a, b);
  Clock::sleepUntilNs(Clock::nowNs() + 2 * kNsPerMs);
  EXPECT_GE(Clock::nowNs() - a, 2 * kNsPerMs);
}

TEST(Clock, MatchesClockMonotonic) {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const TimestampNs mono = fromSecondsAndNs(ts.tv_sec, ts.tv_nsec);
  EXPECT_LT(std::llabs(Clock::nowNs() - mono), 50 * kNsPerMs);
}

TEST(Clock, ConversionsRound) {
  EXPECT_EQ(msToNs(1.5), 1'500'000);
  EXPECT_EQ(msToNs(-0.0000004), 0);
  EXPECT_EQ(sToNs(2.0), 2 * kNsPerS);
  EXPECT_EQ(usToNs(3.0004), 3000);
  EXPECT_DOUBLE_EQ(nsToMs(2'500'000), 2.5);
  EXPECT_DOUBLE_EQ(nsToS(kNsPerS / 4), 0.25);
}

// ---------------------------------------------------------------- pose

TEST(Pose, EulerRoundTripOverRandomAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> yaw(-179.9, 179.9), pitch(-89.5, 89.5),
      roll(-179.9, 179.9);
  for (int i = 0; i < 10000; ++i) {
    const EulerZyxDeg e{roll(rng), pitch(rng), yaw(rng)};
    const EulerZyxDeg back = toEulerZyxDeg(fromEulerZyx(e));
    ASSERT_NEAR(back.roll_deg, e.roll_deg, 1e-7) << i;
    ASSERT_NEAR(back.pitch_deg, e.pitch_deg, 1e-7) << i;
    ASSERT_NEAR(back.yaw_deg, e.yaw_deg, 1e-7) << i;
  }
}

TEST(Pose, QuaternionRoundTripThroughEuler) {
  std::mt19937 rng(11);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    const Eigen::Quaterniond back = fromEulerZyx(toEulerZyxRad(q));
    ASSERT_LT(angularDistanceRad(q, back), 1e-9) << i;
  }
}

TEST(Pose, EulerConventionIsZyxAboutFixedAxes) {
  // Pure yaw of 90 deg turns +x into +y (z up, right-handed).
  const Eigen::Vector3d x = fromEulerZyx(EulerZyxDeg{0, 0, 90}) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  // Pitch of 90 deg turns +x into -z.
  const Eigen::Vector3d p = fromEulerZyx(EulerZyxDeg{0, 90, 0}) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((p + Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  // Yaw is applied last (outermost): R = Rz * Ry * Rx.
  const EulerZyxDeg e{10, 20, 30};
  const Eigen::Matrix3d R = fromEulerZyx(e).toRotationMatrix();
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(degToRad(30), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(degToRad(20), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(degToRad(10), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-12);
}

TEST(Pose, GimbalLockPutsRotationInYaw) {
  const Eigen::Quaterniond q = fromEulerZyx(EulerZyxDeg{25, 90, 40});
  const EulerZyxDeg e = toEulerZyxDeg(q);
  EXPECT_NEAR(e.pitch_deg, 90, 1e-6);
  EXPECT_DOUBLE_EQ(e.roll_deg, 0);
  EXPECT_LT(angularDistanceRad(fromEulerZyx(e), q), 1e-6);
}

TEST(Pose, NormalizedQuaternionRejectsBadInput) {
  auto ok = normalizedQuaternion(Eigen::Quaterniond(2, 0, 0, 0));
  ASSERT_TRUE(ok.ok());
  EXPECT_DOUBLE_EQ(ok->w(), 1.0);

  auto zero = normalizedQuaternion(Eigen::Quaterniond(0, 0, 0, 0));
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.error().message.find("too close to zero"), std::string::npos);

  auto nan = normalizedQuaternion(Eigen::Quaterniond(1, std::nan(""), 0, 0));
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.error().message.find("non-finite"), std::string::npos);

  auto inf = normalizedQuaternion(Eigen::Quaterniond(1, 0, INFINITY, 0));
  EXPECT_FALSE(inf.ok());
}

TEST(Pose, TransformRoundTripAndInterpolation) {
  Pose a;
  a.position_mm = {100, 0, 0};
  a.time_ns = 1000;
  Pose b;
  b.position_mm = {200, 50, 0};
  b.orientation = fromEulerZyx(EulerZyxDeg{0, 0, 90});
  b.time_ns = 3000;
  const Pose mid = interpolate(a, b, 0.5);
  EXPECT_NEAR((mid.position_mm - Eigen::Vector3d(150, 25, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(toEulerZyxDeg(mid.orientation).yaw_deg, 45, 1e-9);
  EXPECT_EQ(mid.time_ns, 2000);
  const Pose back = Pose::fromTransform(b.transform(), b.time_ns);
  EXPECT_NEAR((back.position_mm - b.position_mm).norm(), 0, 1e-12);
  EXPECT_LT(angularDistanceRad(back.orientation, b.orientation), 1e-12);
}

// ---------------------------------------------------------------- config

struct SampleConfig {
  double rate_hz = 60;
  int count = 3;
  bool on = true;
  std::string mode = "sim";
  std::string path = "a.txt";
  std::array<double, 2> k{0.5, 1.0};
};

void bindSample(ConfigBinder& b, SampleConfig& c) {
  auto s = b.section("part", "A sample part");
  s.value("rate_hz", c.rate_hz, {1, 1000}, "Rate");
  s.value("count", c.count, {0, 10}, "Count");
  s.value("on", c.on, "Switch");
  s.choice("mode", c.mode, {"sim", "rapid", "egm"}, "Mode");
  s.value("path", c.path, "Path");
  s.value("k", c.k, {-2, 2}, "Coefficients");
}

Status bindText(const std::string& text, SampleConfig& c) {
  toml::table t = toml::parse(text);
  ConfigBinder b(&t);
  bindSample(b, c);
  return b.finish();
}

TEST(Config, DefaultsWhenEmptyAndValuesWhenGiven) {
  SampleConfig c;
  ASSERT_TRUE(bindText("", c).ok());
  EXPECT_EQ(c.rate_hz, 60);
  ASSERT_TRUE(
      bindText("[part]\nrate_hz = 90\ncount = 7\non = false\nmode = 'egm'\nk = [1, -1.5]\n", c)
          .ok());
  EXPECT_EQ(c.rate_hz, 90);
  EXPECT_EQ(c.count, 7);
  EXPECT_FALSE(c.on);
  EXPECT_EQ(c.mode, "egm");
  EXPECT_EQ(c.k[1], -1.5);
}

TEST(Config, OutOfRangeValueNamesKeyValueAndRange) {
  SampleConfig c;
  auto st = bindText("[part]\nrate_hz = 5000\n", c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("part.rate_hz = 5000"), std::string::npos)
      << st.error().message;
  EXPECT_NE(st.error().message.find("[1, 1000]"), std::string::npos) << st.error().message;
  EXPECT_EQ(c.rate_hz, 60) << "a rejected value must not replace the default";
}

TEST(Config, WrongTypesAreErrors) {
  SampleConfig c;
  auto st = bindText("[part]\ncount = 2.5\non = 'yes'\nrate_hz = 'fast'\nk = [1]\n", c);
  ASSERT_FALSE(st.ok());
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("part.count = 2.5: expected an integer"), std::string::npos) << m;
  EXPECT_NE(m.find("part.on = 'yes': expected true or false"), std::string::npos) << m;
  EXPECT_NE(m.find("part.rate_hz = 'fast': expected a number"), std::string::npos) << m;
  EXPECT_NE(m.find("part.k = [ 1 ]: expected a list of 2 numbers"), std::string::npos) << m;
}

TEST(Config, BadChoiceListsAllowedValues) {
  SampleConfig c;
  auto st = bindText("[part]\nmode = 'ros'\n", c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(
      st.error().message.find("part.mode = 'ros': expected one of \"sim\", \"rapid\", \"egm\""),
      std::string::npos)
      << st.error().message;
}

TEST(Config, UnknownKeysAndSectionsAreErrors) {
  SampleConfig c;
  auto st = bindText("[part]\nrate_hz = 30\nrate_hzz = 30\n[other]\nx = 1\n", c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("part.rate_hzz: unknown key"), std::string::npos);
  EXPECT_NE(st.error().message.find("other: unknown key (section)"), std::string::npos);
  EXPECT_EQ(c.rate_hz, 30);
}

// A retired key is no unknown key: setting it names what replaced it; leaving it out is fine,
// and it appears in neither the example nor the effective configuration.
TEST(Config, RetiredKeysSayWhatReplacedThem) {
  const auto bind = [](const std::string& text, std::string* example) {
    toml::table t = toml::parse(text);
    ConfigBinder b(&t);
    SampleConfig c;
    bindSample(b, c);
    auto part = b.section("part", "A sample part");
    part.retired("speed", "part.rate_hz took its place (in Hz, not rpm)");
    std::ostringstream effective;
    effective << b.effective();
    if (example) *example = b.exampleToml() + "\n" + effective.str();
    return b.finish();
  };
  std::string example;
  ASSERT_TRUE(bind("[part]\nrate_hz = 90\n", &example).ok());
  EXPECT_EQ(example.find("speed"), std::string::npos) << example;
  auto st = bind("[part]\nspeed = 3000\n", nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("part.speed = 3000: removed: part.rate_hz took its place"),
            std::string::npos)
      << st.error().message;
  EXPECT_EQ(st.error().message.find("unknown key"), std::string::npos) << st.error().message;
}

TEST(Config, OverridesParseTomlValuesOrBareStrings) {
  toml::table t;
  ASSERT_TRUE(applyConfigOverride(t, "part.rate_hz=120").ok());
  ASSERT_TRUE(applyConfigOverride(t, "part.mode=rapid").ok());
  ASSERT_TRUE(applyConfigOverride(t, "part.k=[0.1, 0.2]").ok());
  ASSERT_TRUE(applyConfigOverride(t, "part.on=false").ok());
  EXPECT_FALSE(applyConfigOverride(t, "no_equals_sign").ok());
  EXPECT_FALSE(applyConfigOverride(t, "part..x=1").ok());
  EXPECT_FALSE(applyConfigOverride(t, "part.rate_hz.x=1").ok());
  SampleConfig c;
  ConfigBinder b(&t);
  bindSample(b, c);
  ASSERT_TRUE(b.finish().ok());
  EXPECT_EQ(c.rate_hz, 120);
  EXPECT_EQ(c.mode, "rapid");
  EXPECT_EQ(c.k[0], 0.1);
  EXPECT_FALSE(c.on);
}

TEST(Config, ExampleAndEffectiveListEveryKey) {
  SampleConfig c;
  ConfigBinder b(nullptr);
  bindSample(b, c);
  const std::string ex = b.exampleToml();
  for (const char* key :
       {"rate_hz = 60.0", "count = 3", "on = true", "mode = 'sim'", "k = [ 0.5, 1.0 ]"})
    EXPECT_NE(ex.find(key), std::string::npos) << key << "\n" << ex;
  EXPECT_NE(ex.find("[part]"), std::string::npos);
  // The example parses back to the defaults.
  toml::table t = toml::parse(ex);
  SampleConfig back;
  ConfigBinder b2(&t);
  bindSample(b2, back);
  EXPECT_TRUE(b2.finish().ok());
  EXPECT_TRUE(b.effective().at_path("part.count").value<int>() == 3);
}

TEST(Config, LoadFileReportsLineOfSyntaxError) {
  const auto dir = freshDir("config");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.toml") << "[part]\nrate_hz = = 3\n";
  auto r = loadConfigFile(dir / "bad.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("bad.toml' line 2"), std::string::npos) << r.error().message;
  auto missing = loadConfigFile(dir / "missing.toml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("missing.toml"), std::string::npos);
}

// ---------------------------------------------------------------- queue and telemetry

TEST(BoundedQueue, FifoAndFullAndEmpty) {
  BoundedQueue<int> q(4);
  EXPECT_EQ(q.capacity(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.tryPush(i));
  EXPECT_FALSE(q.tryPush(99));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.tryPop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.tryPop(v));
}

TEST(BoundedQueue, ManyProducersLoseNothingAccepted) {
  BoundedQueue<std::int64_t> q(1024);
  constexpr int kProducers = 4, kEach = 20000;
  std::atomic<std::int64_t> pushed_sum{0}, popped_sum{0};
  std::atomic<int> done{0};
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p) {
    producers.emplace_back([&, p] {
      for (int i = 0; i < kEach; ++i) {
        const std::int64_t v = p * kEach + i;
        while (!q.tryPush(v)) std::this_thread::yield();
        pushed_sum += v;
      }
      ++done;
    });
  }
  std::int64_t v;
  int popped = 0;
  while (popped < kProducers * kEach) {
    if (q.tryPop(v)) {
      popped_sum += v;
      ++popped;
    }
  }
  for (auto& t : producers) t.join();
  EXPECT_EQ(pushed_sum.load(), popped_sum.load());
}

struct SampleRecord {
  static constexpr std::array<std::string_view, 3> kColumns{"frame_index", "capture_ns",
                                                            "latency_ms"};
  std::int64_t frame = 0;
  TimestampNs capture_ns = 0;
  double latency_ms = 0;
  std::array<TelemetryValue, 3> row() const { return {frame, capture_ns, latency_ms}; }
};

// The deprecated CSV format (test_mcap.cpp has the MCAP one).
TEST(Telemetry, WritesHeaderRowsAndSummary) {
  const auto dir = freshDir("telemetry");
  {
    auto w = TelemetryWriter::open(dir, {.format = TelemetryFormat::kCsv});
    ASSERT_TRUE(w.ok()) << w.error().message;
    auto s = (*w)->addStream<SampleRecord>("frames");
    ASSERT_TRUE(s.ok());
    for (int i = 0; i < 100; ++i)
      EXPECT_TRUE((*s)->pushRecord(SampleRecord{i, 1000 + i, 0.25 * i}));
    (*w)->flush();
    auto stats = (*w)->stats();
    ASSERT_EQ(stats.size(), 1u);
    EXPECT_EQ(stats[0].written, 100u);
  }
  auto rows = readCsv(dir / "frames.csv");
  ASSERT_EQ(rows.size(), 101u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"frame_index", "capture_ns", "latency_ms"}));
  EXPECT_EQ(rows[5], (std::vector<std::string>{"4", "1004", "1"}));
  auto summary = readCsv(dir / "telemetry_summary.csv");
  ASSERT_EQ(summary.size(), 2u);
  EXPECT_EQ(summary[1], (std::vector<std::string>{"frames", "100", "0", "100"}));
}

TEST(Telemetry, FullQueueDropsAndCountsWithoutBlocking) {
  const auto dir = freshDir("telemetry_full");
  auto w = TelemetryWriter::open(dir, {.queue_capacity_records = 16, .drain_period_ms = 1000});
  ASSERT_TRUE(w.ok());
  auto s = (*w)->addStream("burst", {"i_count"});
  ASSERT_TRUE(s.ok());
  int accepted = 0;
  for (int i = 0; i < 1000; ++i) accepted += (*s)->push({i}) ? 1 : 0;
  EXPECT_LT(accepted, 1000);
  EXPECT_EQ((*s)->accepted(), static_cast<std::uint64_t>(accepted));
  EXPECT_EQ((*s)->dropped(), static_cast<std::uint64_t>(1000 - accepted));
  (*w)->flush();
  EXPECT_EQ((*w)->stats()[0].written, static_cast<std::uint64_t>(accepted));
}

TEST(Telemetry, StreamRegistrationErrors) {
  const auto dir = freshDir("telemetry_reg");
  auto w = TelemetryWriter::open(dir);
  ASSERT_TRUE(w.ok());
  auto a = (*w)->addStream("s", {"a_ns"});
  auto again = (*w)->addStream("s", {"a_ns"});
  ASSERT_TRUE(a.ok() && again.ok());
  EXPECT_EQ(*a, *again);
  EXPECT_FALSE((*w)->addStream("s", {"b_ns"}).ok());
  EXPECT_FALSE((*w)->addStream("empty", std::span<const std::string_view>{}).ok());
  auto bad = TelemetryWriter::open("/proc/periscope_cannot_exist");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("/proc/periscope_cannot_exist"), std::string::npos);
}

void checkSignalStopKeepsEveryRecord(int signo) {
  const auto dir = freshDir("telemetry_signal_" + std::to_string(signo));
  const std::string out_file = (dir.string() + ".stdout");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::string exe = TELEMETRY_SIGNAL_CHILD;
  std::string arg = dir.string();
  char* argv[] = {exe.data(), arg.data(), nullptr};
  pid_t pid;
  ASSERT_EQ(posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv, environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  // Let it write a few thousand bytes of records (its handlers are in place once the file
  // exists), then stop it by signal. Waiting on the file, not a fixed time: a loaded machine may
  // take seconds to get the child going.
  const bool filled = test::waitUntil([&] {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(dir / "frames.csv", ec);
    return !ec && bytes > 8192;
  });
  EXPECT_TRUE(filled) << "the child wrote no records within 20 s";
  ASSERT_EQ(kill(pid, signo), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "child did not exit cleanly after signal " << signo;
  ASSERT_EQ(WEXITSTATUS(status), 0);

  std::ifstream out(out_file);
  std::string word;
  long long accepted = -1;
  out >> word >> accepted;
  ASSERT_EQ(word, "accepted");
  ASSERT_GT(accepted, 100) << "the child wrote too little to make the test meaningful";

  auto rows = readCsv(dir / "frames.csv");
  ASSERT_EQ(static_cast<long long>(rows.size()), accepted + 1);
  for (long long i = 1; i <= accepted; ++i) {
    ASSERT_EQ(rows[i].size(), 3u) << "row " << i << " is incomplete";
    ASSERT_EQ(std::stoll(rows[i][0]), i - 1) << "row " << i;
    ASSERT_DOUBLE_EQ(std::stod(rows[i][2]), 1.5 * static_cast<double>(i - 1));
  }
  auto summary = readCsv(dir / "telemetry_summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  for (std::size_t i = 1; i < summary.size(); ++i) {
    EXPECT_EQ(summary[i][1], summary[i][3]) << "stream " << summary[i][0] << " lost records";
    EXPECT_EQ(summary[i][2], "0");
  }
  auto robot = readCsv(dir / "robot.csv");
  for (std::size_t i = 1; i < robot.size(); ++i) ASSERT_EQ(robot[i].size(), 2u);
}

TEST(Telemetry, SigtermStopKeepsEveryAcceptedRecord) {
  checkSignalStopKeepsEveryRecord(SIGTERM);
}
TEST(Telemetry, SigintStopKeepsEveryAcceptedRecord) {
  checkSignalStopKeepsEveryRecord(SIGINT);
}

TEST(TelemetryConfig, BindsDefaults) {
  TelemetryConfig c;
  toml::table t = toml::parse("queue_capacity_records = 8\n");
  ConfigBinder b(&t);
  bindTelemetryConfig(b, c);
  auto st = b.finish();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("queue_capacity_records = 8"), std::string::npos);
}

}  // namespace
}  // namespace periscope::core

#include "core/latest_value.h"
#include "core/pose_history.h"

namespace periscope::core {
namespace {

TEST(LatestValue, HandsOverOnlyTheNewest) {
  LatestValue<int> v;
  int out = -1;
  EXPECT_FALSE(v.take(out));
  v.publish(1);
  v.publish(2);
  v.publish(3);
  ASSERT_TRUE(v.take(out));
  EXPECT_EQ(out, 3);
  EXPECT_FALSE(v.take(out));
  std::thread producer([&] {
    for (int i = 1; i <= 100000; ++i) v.publish(i);
  });
  int last = 0;
  while (last < 100000) {
    if (v.take(out)) {
      ASSERT_GT(out, last);  // never goes backwards, never a torn value
      last = out;
    }
  }
  producer.join();
}

Pose yawPose(TimestampNs t, double yaw_deg, double x_mm) {
  Pose p;
  p.time_ns = t;
  p.position_mm = {x_mm, 0, 0};
  p.orientation = fromEulerZyx(EulerZyxDeg{0, 0, yaw_deg});
  return p;
}

TEST(PoseHistory, InterpolatesBetweenSamples) {
  PoseHistory h(16);
  EXPECT_FALSE(h.at(0).has_value());
  h.push(yawPose(1000, 0, 0));
  h.push(yawPose(2000, 10, 100));
  h.push(yawPose(3000, 30, 300));
  auto p = h.at(2500);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->position_mm.x(), 200, 1e-9);
  EXPECT_NEAR(toEulerZyxDeg(p->orientation).yaw_deg, 20, 1e-9);
  EXPECT_EQ(p->time_ns, 2500);
  EXPECT_FALSE(h.at(500).has_value()) << "before the oldest sample";
  EXPECT_TRUE(h.at(3000 + 10).has_value()) << "slightly after the newest: the newest";
  EXPECT_FALSE(h.at(3000 + 100'000'000).has_value()) << "stale feedback";
  h.push(yawPose(2500, 0, 0));
  EXPECT_EQ(h.ignoredCount(), 1u);
}

TEST(PoseHistory, WrapsAndForgetsOldSamples) {
  PoseHistory h(8);
  for (int i = 0; i < 100; ++i) h.push(yawPose(i * 1000, i * 0.1, i));
  EXPECT_FALSE(h.at(10'000).has_value());
  auto p = h.at(97'500);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->position_mm.x(), 97.5, 1e-9);
}

TEST(PoseHistory, InterpolatesAtCaptureTimesWithinTheRing) {
  PoseHistory h(4);  // the robot link's use: feedback poses, asked at capture times
  EXPECT_FALSE(h.at(0));
  for (int i = 0; i < 6; ++i) {
    Pose p;
    p.position_mm = {10.0 * i, 0, 0};
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()));
    p.time_ns = 1000 * i;
    h.push(p);
  }
  Pose stale;
  stale.time_ns = 500;  // older than the newest: ignored
  h.push(stale);
  EXPECT_EQ(h.size(), 4u);  // samples 2..5 kept
  EXPECT_FALSE(h.at(1999));
  ASSERT_TRUE(h.at(2500)) << "all `capacity` samples stay readable";
  EXPECT_NEAR(h.at(2500)->position_mm.x(), 25.0, 1e-9);
  EXPECT_FALSE(h.at(5001, 0)) << "no extrapolation past the newest";
  const auto mid = h.at(3250);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->position_mm.x(), 32.5, 1e-9);
  EXPECT_NEAR(angularDistanceRad(mid->orientation, Eigen::Quaterniond::Identity()), 0.325, 1e-9);
  EXPECT_EQ(mid->time_ns, 3250);
  ASSERT_TRUE(h.at(5000));
  EXPECT_NEAR(h.at(5000)->position_mm.x(), 50.0, 1e-12);
}

TEST(PoseHistory, ConcurrentReaderSeesOnlyConsistentPoses) {
  PoseHistory h(64);
  std::atomic<bool> done{false}, reading{false};
  std::thread writer([&] {
    // On a busy machine the reader may start late: write only once it reads, so they overlap.
    while (!reading) std::this_thread::yield();
    for (int i = 1; i <= 200000; ++i) h.push(yawPose(i * 1000, 0, i));  // x == time / 1000
    done = true;
  });
  std::uint64_t checked = 0;
  reading = true;
  while (!done || checked == 0) {
    if (auto p = h.newest()) {
      ASSERT_DOUBLE_EQ(p->position_mm.x() * 1000, static_cast<double>(p->time_ns));
      ++checked;
    }
  }
  writer.join();
  EXPECT_GT(checked, 0u);
}

}  // namespace
}  // namespace periscope::core

namespace periscope::core {

TEST(Pose, RotationVectorRoundTripsAndTakesTheShortWay) {
  const Eigen::Vector3d v(0.3, -1.2, 2.0);  // |v| < pi
  const Eigen::Quaterniond q = fromRotationVector(v);
  EXPECT_NEAR((rotationVector(q) - v).norm(), 0.0, 1e-12);
  // -q is the same rotation: the same vector comes back, not the long way round.
  EXPECT_NEAR((rotationVector(Eigen::Quaterniond(-q.coeffs())) - v).norm(), 0.0, 1e-12);
  EXPECT_NEAR(rotationVector(Eigen::Quaterniond::Identity()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(angularDistanceRad(fromRotationVector(Eigen::Vector3d(1e-14, 0, 0)),
                                 Eigen::Quaterniond::Identity()),
              0.0, 1e-12);
}

}  // namespace periscope::core

#include "core/backend_library.h"

namespace periscope::core {
namespace {

// Every way a back end can fail to load is an error naming the file and the reason.
TEST(BackendLibrary, FailuresNameTheFileAndWhy) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_backend_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const BackendLibrary missing{"libperiscope_none.so", "entry_v1", "the test back end"};
  auto r = loadBackendFrom(missing, {dir});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("the test back end is not available"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find((dir / "libperiscope_none.so").string() + ": no such file"),
            std::string::npos)
      << r.error().message;

  // Not an ELF object: the loader's own reason.
  { std::ofstream(dir / "libperiscope_garbage.so") << std::string(4096, 'x'); }
  auto garbage = loadBackendFrom({"libperiscope_garbage.so", "entry_v1", "x"}, {dir});
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error().message.find("libperiscope_garbage.so"), std::string::npos)
      << garbage.error().message;
  EXPECT_NE(garbage.error().message.find("header"), std::string::npos)  // "invalid ELF header"
      << garbage.error().message;

  // A real library without the entry point (libm has no periscope_* symbol).
  const std::filesystem::path libm = "/lib/x86_64-linux-gnu/libm.so.6";
  if (std::filesystem::exists(libm)) {
    auto foreign =
        loadBackendFrom({"libm.so.6", "periscope_test_entry_v1", "x"}, {dir, libm.parent_path()});
    ASSERT_FALSE(foreign.ok());
    EXPECT_NE(foreign.error().message.find("has no entry point periscope_test_entry_v1"),
              std::string::npos)
        << foreign.error().message;
  }
  std::filesystem::remove_all(dir);
}

// PERISCOPE_BACKEND_DIR replaces the default folder; without it the folder is found relative to
// the running program (the build tree puts back ends where an installed package does).
TEST(BackendLibrary, SearchFolderFollowsTheProgramOrTheEnvironment) {
  const char* saved = std::getenv("PERISCOPE_BACKEND_DIR");
  const std::string restore = saved ? saved : "";
  ::unsetenv("PERISCOPE_BACKEND_DIR");
  auto dirs = backendSearchDirs();
  ASSERT_EQ(dirs.size(), 1u);
  const auto exe_dir = std::filesystem::read_symlink("/proc/self/exe").parent_path();
  EXPECT_EQ(dirs[0].filename(), "periscope") << dirs[0];
  const std::string below = dirs[0].string(), prefix = exe_dir.parent_path().string() + "/";
  EXPECT_EQ(below.rfind(prefix, 0), 0u) << dirs[0] << " is not beside " << exe_dir;
  ::setenv("PERISCOPE_BACKEND_DIR", "/opt/elsewhere", 1);
  dirs = backendSearchDirs();
  ASSERT_EQ(dirs.size(), 1u);
  EXPECT_EQ(dirs[0], "/opt/elsewhere");
  if (saved)
    ::setenv("PERISCOPE_BACKEND_DIR", restore.c_str(), 1);
  else
    ::unsetenv("PERISCOPE_BACKEND_DIR");
}

}  // namespace
}  // namespace periscope::core

// The frame mailbox (core/frame_mailbox.h): a camera's hand-off to the display.
#include <atomic>
#include <chrono>
#include <set>

#include "core/capture_telemetry.h"
#include "core/frame_mailbox.h"

namespace periscope::core {
namespace {

StereoFrame numberedFrame(std::int64_t seq) {
  StereoFrame f;
  f.resize(8, 2, PixelFormat::kGray8);
  f.sequence = seq;
  f.pixels[0] = static_cast<std::uint8_t>(seq);
  return f;
}

TEST(FrameMailbox, EmptyMailboxGivesNothing) {
  FrameMailbox box;
  StereoFrame out;
  EXPECT_FALSE(box.takeNewest(out));
}

TEST(FrameMailbox, ConsumerGetsNewestAndOlderOnesCountAsDropped) {
  FrameMailbox box;
  for (int i = 1; i <= 3; ++i) {
    auto f = numberedFrame(i);
    box.publish(f);
  }
  StereoFrame out;
  ASSERT_TRUE(box.takeNewest(out));
  EXPECT_EQ(out.sequence, 3);
  EXPECT_EQ(out.pixels[0], 3);
  EXPECT_GT(out.publish_ns, 0);
  EXPECT_EQ(box.droppedCount(), 2u);
  EXPECT_FALSE(box.takeNewest(out)) << "the same frame is never handed out twice";
  auto f = numberedFrame(4);
  box.publish(f);
  ASSERT_TRUE(box.takeNewest(out));
  EXPECT_EQ(out.sequence, 4);
  EXPECT_EQ(box.publishedCount(), 4u);
  EXPECT_EQ(box.takenCount(), 2u);
  EXPECT_EQ(box.droppedCount(), 2u);
}

TEST(FrameMailbox, BuffersAreRecycledWithoutAllocationOnceWarm) {
  FrameMailbox box;
  StereoFrame producer, consumer;
  std::set<const std::uint8_t*> warm, later;
  for (int i = 0; i < 60; ++i) {
    producer.resize(64, 8, PixelFormat::kBgr8);
    producer.sequence = i;
    auto& seen = i < 20 ? warm : later;
    seen.insert(producer.pixels.data());
    box.publish(producer);
    if (i % 3 == 0) {
      ASSERT_TRUE(box.takeNewest(consumer));
    }
    seen.insert(consumer.pixels.data());
  }
  // Five frames exist (producer, consumer, three slots); once each buffer has been sized, the
  // same buffers keep circulating and no new one is ever allocated.
  for (const auto* p : later) EXPECT_TRUE(warm.count(p)) << "a buffer was allocated after warm-up";
  EXPECT_LE(later.size(), 5u);
}

TEST(FrameMailbox, WritesOneCaptureCsvRowPerPublishedFrame) {
  const auto dir = test::freshTempDir("telemetry");
  {
    auto writer = TelemetryWriter::open(dir, {.format = TelemetryFormat::kCsv});
    ASSERT_TRUE(writer.ok()) << writer.error().message;
    auto stream = (*writer)->addStream<CaptureRecord>("capture");
    ASSERT_TRUE(stream.ok()) << stream.error().message;
    FrameMailbox box;
    box.setTelemetry(*stream);
    for (int i = 0; i < 3; ++i) {
      auto f = numberedFrame(10 + i);
      f.capture_ns = 1000 + i;
      box.publish(f);
    }
  }
  std::ifstream in(dir / "capture.csv");
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "seq_index,capture_ns,publish_ns,dropped_count");
  std::vector<std::string> rows;
  while (std::getline(in, row)) rows.push_back(row);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].rfind("10,1000,", 0), 0u) << rows[0];
  EXPECT_EQ(rows[2].rfind("12,1002,", 0), 0u) << rows[2];
  EXPECT_EQ(rows[0].substr(rows[0].rfind(',')), ",0");
  EXPECT_EQ(rows[2].substr(rows[2].rfind(',')), ",2") << "two untaken frames replaced by then";
}

TEST(FrameMailbox, FastProducerSlowConsumerAlwaysSeesNewerFramesAndCountsDrops) {
  FrameMailbox box;
  constexpr int kFrames = 20000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    StereoFrame f;
    for (int i = 1; i <= kFrames; ++i) {
      f.resize(16, 4, PixelFormat::kGray8);
      f.sequence = i;
      std::fill(f.pixels.begin(), f.pixels.end(), static_cast<std::uint8_t>(i));
      box.publish(f);
    }
    done = true;
  });
  StereoFrame out;
  std::int64_t last = 0;
  std::uint64_t taken = 0;
  bool consistent = true;
  while (!done || last < kFrames) {
    if (box.takeNewest(out)) {
      if (out.sequence <= last) consistent = false;
      for (auto p : out.pixels) {
        if (p != static_cast<std::uint8_t>(out.sequence)) consistent = false;  // torn frame
      }
      last = out.sequence;
      ++taken;
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // slow consumer
    }
  }
  producer.join();
  EXPECT_TRUE(consistent) << "frames must arrive newer each time and never torn";
  EXPECT_EQ(last, kFrames) << "the last frame is always delivered";
  EXPECT_EQ(box.takenCount(), taken);
  EXPECT_EQ(box.droppedCount() + taken, static_cast<std::uint64_t>(kFrames));
  EXPECT_GT(box.droppedCount(), 0u);
}

// tests/test_main.cpp gives each test program a runtime directory of its own, as XDG requires
// one (mode 0700): the runs its tests start put their default e-stop socket there, so test
// programs run side by side (`ctest -j2`) never bind one another's.
TEST(TestMain, EachTestProgramHasAPrivateRuntimeDirectory) {
  const char* dir = std::getenv("XDG_RUNTIME_DIR");
  ASSERT_NE(dir, nullptr);
  EXPECT_EQ(std::filesystem::path(dir), test::tempRoot() / "xdg-runtime");
  struct stat st {};
  ASSERT_EQ(::stat(dir, &st), 0) << dir;
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(st.st_uid, ::getuid());
}

}  // namespace
}  // namespace periscope::core
