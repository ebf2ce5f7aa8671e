// tests/test_app.cpp — the `periscope` command line: help, version, config printing and errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/app_config.h"
#include "test_support.h"

namespace periscope::app {
namespace {

using test::runPeriscope;

TEST(Cli, HelpAndVersion) {
  auto help = runPeriscope("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("config"), std::string::npos) << help.out;
  auto version = runPeriscope("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("periscope 0."), std::string::npos) << version.out;
}

TEST(Cli, ConfigPrintShowsOverrides) {
  auto r = runPeriscope("config --print --set telemetry.drain_period_ms=7");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("drain_period_ms = 7"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[telemetry]"), std::string::npos) << r.out;
}

TEST(Cli, BadConfigExitsNonZeroNamingTheKey) {
  auto bad = runPeriscope("config --print --set telemetry.drain_period_ms=0");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("telemetry.drain_period_ms = 0: out of range [1, 1000]"),
            std::string::npos)
      << bad.out;
  auto unknown = runPeriscope("config --print --set telemetry.colour=blue");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.out.find("telemetry.colour: unknown key"), std::string::npos) << unknown.out;
  auto missing = runPeriscope("--config /nonexistent/periscope.toml config --print");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.out.find("/nonexistent/periscope.toml"), std::string::npos) << missing.out;
  auto nosub = runPeriscope("");
  EXPECT_NE(nosub.exit_code, 0);
}

TEST(Cli, ConfigFileIsRead) {
  const auto file = std::filesystem::temp_directory_path() / "periscope_test_app.toml";
  std::ofstream(file) << "[telemetry]\nqueue_capacity_records = 4096\n";
  auto r = runPeriscope("--config " + file.string() + " config --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("queue_capacity_records = 4096"), std::string::npos) << r.out;
}

TEST(ExampleConfig, CommittedFileMatchesTheCode) {
  std::ifstream in(std::string(PERISCOPE_SOURCE_DIR) + "/periscope.toml");
  ASSERT_TRUE(in) << "periscope.toml missing from the repository root";
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), exampleConfigToml())
      << "periscope.toml is out of date: regenerate it with `periscope config --example > "
         "periscope.toml`";
  // And it loads without error.
  auto loaded = loadAppConfig(std::filesystem::path(PERISCOPE_SOURCE_DIR) / "periscope.toml", {});
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
}

// record-pose from the synthetic source, then again from that log replayed in steps: the replay
// reproduces the recorded rows (issue 6).
TEST(RecordPose, WritesALogThatReplays) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto rec = dir / ("periscope_test_record_" + std::to_string(::getpid()) + ".csv");
  const auto rep = dir / ("periscope_test_replay_" + std::to_string(::getpid()) + ".csv");
  auto r = runPeriscope("record-pose --duration-s 0.2 --poll-hz 100 -o " + rec.string() +
                        " --set pose.synthetic_seed=4");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::ifstream in(rec);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header, "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz");
  EXPECT_EQ(std::count(first.begin(), first.end(), ','), 7) << first;
  auto replay = runPeriscope("record-pose --duration-s 0.1 --poll-hz 100 -o " + rep.string() +
                             " --set pose.source=log --set pose.log_mode=stepped"
                             " --set pose.log_file=" +
                             rec.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  std::ifstream in2(rep);
  std::string header2, first2;
  std::getline(in2, header2);
  std::getline(in2, first2);
  EXPECT_EQ(header2, header);
  // Same pose (columns after time_ns), new timestamps.
  EXPECT_EQ(first2.substr(first2.find(',')), first.substr(first.find(','))) << first2;
  auto bad = runPeriscope("record-pose --set pose.source=log --set pose.log_file=/nonexistent.csv");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("cannot open pose log /nonexistent.csv"), std::string::npos) << bad.out;
  std::filesystem::remove(rec);
  std::filesystem::remove(rep);
}

}  // namespace
}  // namespace periscope::app
