// tests/test_app.cpp — the `periscope` command line: help, version, config printing and errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis/latency_stats.h"
#include "app/src/app_config.h"
#include "app/src/run/run_summary.h"
#include "core/frames_csv.h"
#include "core/run_folder.h"
#include "core/telemetry_log.h"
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

// Start-up maps only what every command needs: the heavy media stack (OpenCV videoio/imgcodecs,
// FFmpeg and GDAL behind them) is the media back end's, loaded on first use (docs/backends.md).
TEST(Cli, VersionLoadsNoMediaLibraries) {
  auto r = test::runCommand("LD_DEBUG=libs " + std::string(PERISCOPE_EXE) + " --version");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  ASSERT_NE(r.out.find("calling init:"), std::string::npos) << "LD_DEBUG gave nothing: " << r.out;
  for (const char* lib : {"libopencv_videoio", "libopencv_imgcodecs", "libavformat", "libavcodec",
                          "libgdal", "libperiscope_media"})
    EXPECT_EQ(r.out.find(lib), std::string::npos) << lib << " is loaded at start-up";
  // Every object the loader initialises: far fewer than ffmpeg's ~215 (57 when this was written).
  std::size_t objects = 0;
  for (std::size_t at = 0; (at = r.out.find("calling init:", at)) != std::string::npos; ++at)
    ++objects;
  EXPECT_LE(objects, 100u) << r.out;
}

// A command that needs the media back end and cannot find it says so, naming the library, where
// it looked and how to fix it; commands that do not need it are unaffected.
TEST(Cli, AMissingMediaBackEndIsAClearError) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_nobackend_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string env = "PERISCOPE_BACKEND_DIR=" + dir.string() + " ";
  const std::string image = (dir / "frame.png").string();
  {
    std::ofstream png(image, std::ios::binary);  // never decoded: the back end is missing
    png << "not really";
  }
  auto r = test::runCommand(env + PERISCOPE_EXE + " render --reference --input " + image);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("the media back end"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find((dir / "libperiscope_media.so").string() + ": no such file"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("PERISCOPE_BACKEND_DIR"), std::string::npos) << r.out;
  EXPECT_EQ(test::runCommand(env + PERISCOPE_EXE + " config --print").exit_code, 0);
  std::filesystem::remove_all(dir);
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
  auto nosub = runPeriscope("");
  EXPECT_EQ(nosub.exit_code, 2);
}

// One exit-code table (docs/commands.md, "Exit codes"): every way to get the command line wrong
// is 2.
TEST(Cli, UsageErrorsExitTwoAndSayWhatWasWrong) {
  auto missing = runPeriscope("--config /nonexistent/periscope.toml config --print");
  EXPECT_EQ(missing.exit_code, 2) << missing.out;
  EXPECT_NE(missing.out.find("/nonexistent/periscope.toml"), std::string::npos) << missing.out;
  auto flag = runPeriscope("run --no-such-flag");
  EXPECT_EQ(flag.exit_code, 2) << flag.out;
  EXPECT_NE(flag.out.find("--no-such-flag"), std::string::npos) << flag.out;
  auto choice = runPeriscope("run --robot ufo");
  EXPECT_EQ(choice.exit_code, 2) << choice.out;
  auto typo = runPeriscope("--log-level warn frobnicate --now");
  EXPECT_EQ(typo.exit_code, 2) << typo.out;
  EXPECT_NE(typo.out.find("unknown subcommand 'frobnicate'"), std::string::npos) << typo.out;
  EXPECT_NE(typo.out.find("run, config"), std::string::npos) << typo.out;
  EXPECT_NE(typo.out.find("sim-robot"), std::string::npos) << typo.out;
  auto none = runPeriscope("--log-level warn");
  EXPECT_EQ(none.exit_code, 2) << none.out;
  EXPECT_NE(none.out.find("The subcommands are: run, config"), std::string::npos) << none.out;
  // A bad network address is an invalid configuration, refused before the node starts anything.
  auto node = runPeriscope("--set network.headset_address='\"999.1.1.1\"' robot-node --seconds 1");
  EXPECT_EQ(node.exit_code, 2) << node.out;
  EXPECT_NE(node.out.find("network.headset_address = '999.1.1.1'"), std::string::npos) << node.out;
  EXPECT_EQ(node.out.find("virtual controller"), std::string::npos) << node.out;
  // Help and version are not errors.
  EXPECT_EQ(runPeriscope("run --help").exit_code, 0);
}

// The README's main-job command on a machine with no sound card (and no JACK server): what the
// operator sees before the summary is Periscope's own few lines, not ALSA's or JACK's chatter.
TEST(Cli, MainJobIsQuietWithoutASoundCard) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_quiet_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string env = "JACK_DEFAULT_SERVER=periscope_absent_" + std::to_string(::getpid()) +
                          " JACK_NO_START_SERVER=1 ";
  auto r = test::runCommand("cd " + dir.string() + " && " + env + PERISCOPE_EXE +
                            " run --headless --seconds 3 --engage");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto summary_at = r.out.find("periscope run: ");
  ASSERT_NE(summary_at, std::string::npos) << r.out;
  const std::string before = r.out.substr(0, summary_at);
  EXPECT_LE(std::count(before.begin(), before.end(), '\n'), 15) << before;
  EXPECT_EQ(r.out.find("ALSA lib"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("Cannot connect to server"), std::string::npos) << r.out;
  // Every line before the summary is one of Periscope's log lines.
  std::istringstream lines(before);
  for (std::string line; std::getline(lines, line);)
    EXPECT_EQ(line.rfind("[", 0), 0u) << "not a Periscope log line: " << line;
  // The run said where its output went, and the folder and link are there.
  EXPECT_NE(r.out.find("runs/latest points here"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "runs" / "latest"));
  ASSERT_TRUE(std::filesystem::exists(dir / "runs" / "latest" / "run.mcap"));
  {
    // The run loop's frames have the columns `periscope render --telemetry` writes too.
    auto log = core::readTelemetryMcap(dir / "runs" / "latest" / "run.mcap");
    ASSERT_TRUE(log.ok()) << log.error().message;
    EXPECT_TRUE(log->complete);
    ASSERT_NE(log->table("frames"), nullptr);
    std::vector<std::string> expected(core::kFramesCsvColumns.begin(),
                                      core::kFramesCsvColumns.end());
    EXPECT_EQ(log->table("frames")->columns, expected);
    EXPECT_FALSE(log->run_config_toml.empty()) << "no /run/config";
  }
  // And the summary explains itself: no 0.00 for what was never measured, one prefix each.
  const std::string summary = r.out.substr(summary_at);
  EXPECT_EQ(summary.find("audio:  AUDIO"), std::string::npos) << summary;
  EXPECT_NE(summary.find("  pose:   synthetic"), std::string::npos) << summary;
  EXPECT_NE(summary.find("  view:   reprojection on"), std::string::npos) << summary;
  EXPECT_NE(summary.find("  output: runs/"), std::string::npos) << summary;
  std::filesystem::remove_all(dir);
}

// With ALSA's messages routed into the log they still exist, at debug level.
TEST(Cli, AlsaMessagesGoToTheDebugLog) {
  auto r = runPeriscope("--log-level debug audio --list --set audio.host_api=alsa");
  EXPECT_EQ(r.out.find("ALSA lib"), std::string::npos) << r.out;
  if (!std::filesystem::exists("/proc/asound/cards")) {
    EXPECT_NE(r.out.find("[debug] ALSA: "), std::string::npos) << r.out;
  }
}

TEST(RunSummary, UnmeasuredStagesSayNoSamplesAndPrefixesAppearOnce) {
  run::RunSummary s;
  s.frames = 10;
  s.seconds = 1;
  s.targets_sent = 5496;
  s.stages = {analysis::makeDistribution("GPU pass", "ms", {}),
              analysis::makeDistribution("frame time", "ms", {10.0, 20.0})};
  s.robot_status = "sim/rapid connected sent 2286";
  s.audio_status = "no sound (no device)";
  s.pose_status = run::poseStatusLine("synthetic: seed 1", 500, 1.0, 2'000'000);
  const std::string t = s.text();
  const auto gpu_at = t.find("GPU pass");
  ASSERT_NE(gpu_at, std::string::npos) << t;
  const std::string gpu_line = t.substr(gpu_at, t.find('\n', gpu_at) - gpu_at);
  EXPECT_NE(gpu_line.find("no samples"), std::string::npos) << gpu_line;
  EXPECT_EQ(gpu_line.find("0.00"), std::string::npos) << gpu_line;
  EXPECT_EQ(t.find("5496"), std::string::npos) << "one count of targets sent: the link's\n" << t;
  EXPECT_NE(t.find("  audio:  no sound (no device)\n"), std::string::npos) << t;
  EXPECT_NE(t.find("  pose:   synthetic: seed 1: 500 samples (500 /s), last 2 ms ago"),
            std::string::npos)
      << t;
  EXPECT_EQ(run::poseStatusLine("openhmd: Rift", 0, 3.0, -1), "openhmd: Rift: no samples");
}

// Reprojection that had no camera pose to work from says so, and why when the link has none.
TEST(RunSummary, ViewLineSaysWhenFramesHadNoCameraPoseAtCapture) {
  EXPECT_EQ(run::viewStatusLine(0, 0, true), "reprojection off");
  EXPECT_EQ(run::viewStatusLine(300, 0, true),
            "reprojection on, 300 frames, each from the camera pose at capture");
  const std::string some = run::viewStatusLine(300, 12, true);
  EXPECT_NE(some.find("12 of 300 frames had no camera pose at capture"), std::string::npos) << some;
  EXPECT_EQ(some.find("RAPID"), std::string::npos) << some;
  const std::string none = run::viewStatusLine(300, 300, false);
  EXPECT_NE(none.find("300 of 300"), std::string::npos) << none;
  EXPECT_NE(none.find("the robot link reports no arm pose"), std::string::npos) << none;
  run::RunSummary s;
  s.view_status = none;
  EXPECT_NE(s.text().find("  view:   " + none + "\n"), std::string::npos) << s.text();
}

// Each run gets its own folder; runs/latest follows the newest, and a real directory in its
// place (an older Periscope's) is left alone with a warning.
TEST(RunFolder, EachRunItsOwnFolderAndLatestFollows) {
  const auto base = std::filesystem::temp_directory_path() /
                    ("periscope_test_runs_" + std::to_string(::getpid()));
  std::filesystem::remove_all(base);
  core::TelemetryConfig c;
  c.directory = (base / "<date-time>").string();
  c.latest_link = (base / "latest").string();
  const auto t = std::chrono::system_clock::now();
  auto a = core::prepareRunFolder(c, t);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = core::prepareRunFolder(c, t);  // the same second
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_NE(a->directory, b->directory);
  EXPECT_EQ(b->directory.string(), a->directory.string() + "-2");
  EXPECT_TRUE(std::filesystem::is_directory(a->directory));
  EXPECT_EQ(std::filesystem::canonical(base / "latest"), std::filesystem::canonical(b->directory));
  EXPECT_TRUE(b->warning.empty()) << b->warning;
  EXPECT_NE(b->describe().find("latest points here"), std::string::npos) << b->describe();

  std::filesystem::remove(base / "latest");
  std::filesystem::create_directories(base / "latest");
  std::ofstream(base / "latest" / "frames.csv") << "old\n";
  auto d = core::prepareRunFolder(c, t + std::chrono::seconds(5));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_NE(d->warning.find("not a symlink"), std::string::npos) << d->warning;
  EXPECT_TRUE(d->link.empty());
  EXPECT_TRUE(std::filesystem::exists(base / "latest" / "frames.csv"));

  // No token: exactly the folder asked for, and the link untouched.
  c.directory = (base / "fixed").string();
  auto f = core::prepareRunFolder(c, t);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->directory, base / "fixed");
  EXPECT_TRUE(f->link.empty());
  // A folder that cannot be made is an error naming it.
  c.directory = "/proc/periscope/<date-time>";
  auto bad = core::prepareRunFolder(c, t);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("/proc/periscope"), std::string::npos);
  std::filesystem::remove_all(base);
}

TEST(Cli, ConfigFileIsRead) {
  const auto file = test::tempFile("config_file_is_read.toml");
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
// reproduces the recorded rows.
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
