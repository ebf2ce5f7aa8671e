// tests/test_runs.cpp — the runs folder (`periscope runs list | prune`, app/src/runs_folder.h):
// which folders are runs, oldest first, pruning by count and by age, and a run that is being
// written refused however it is asked for; and a whole `periscope run` whose telemetry disk
// fills (a small tmpfs) or whose file size is limited (ulimit -f): the run goes on.
#include <gtest/gtest.h>

#include <fstream>

#include "core/runs_folder.h"
#include "core/telemetry.h"
#include "core/telemetry_log.h"
#include "test_support.h"

namespace periscope::app {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A finished MCAP run folder `name`, last written `age` ago.
fs::path makeRun(const fs::path& runs, const std::string& name, fs::file_time_type::duration age) {
  const auto dir = runs / name;
  {
    auto w = core::TelemetryWriter::open(dir);
    EXPECT_TRUE(w.ok());
    auto s = (*w)->addStream("burst", {"i_count"});
    EXPECT_TRUE(s.ok());
    for (int i = 0; i < 10; ++i) (*s)->push({i});
  }
  const auto when = fs::file_time_type::clock::now() - age;
  for (const auto& e : fs::directory_iterator(dir)) fs::last_write_time(e.path(), when);
  return dir;
}

TEST(Runs, ListsRunFoldersOldestFirstAndLeavesOtherThingsOut) {
  const auto runs = test::freshTempDir("runs_list");
  makeRun(runs, "2026-12-01_10-00-00", 48h);
  makeRun(runs, "2026-12-02_10-00-00", 24h);
  fs::create_directories(runs / "not-a-run");
  std::ofstream(runs / "not-a-run" / "notes.txt") << "hello";
  fs::create_directory_symlink("2026-12-02_10-00-00", runs / "latest");
  // A CSV run of the deprecated format counts too.
  fs::create_directories(runs / "csv-run");
  std::ofstream(runs / "csv-run" / "head_pose.csv") << "time_ns\n";
  fs::last_write_time(runs / "csv-run" / "head_pose.csv", fs::file_time_type::clock::now() - 72h);
  auto list = core::listRunFolders(runs);
  ASSERT_TRUE(list.ok()) << list.error().message;
  ASSERT_EQ(list->size(), 3u);
  EXPECT_EQ((*list)[0].path.filename(), "csv-run");
  EXPECT_EQ((*list)[1].path.filename(), "2026-12-01_10-00-00");
  EXPECT_EQ((*list)[2].path.filename(), "2026-12-02_10-00-00");
  EXPECT_TRUE((*list)[1].complete);
  EXPECT_EQ((*list)[1].mcap_files, 1u);
  EXPECT_GT((*list)[1].bytes, 100u);
  EXPECT_FALSE((*list)[1].in_use);
  EXPECT_FALSE(core::listRunFolders(runs / "missing").ok());
}

TEST(Runs, PruneKeepsTheNewestNAndRemovesTheLinkToARemovedRun) {
  const auto runs = test::freshTempDir("runs_keep");
  const auto a = makeRun(runs, "a", 30h), b = makeRun(runs, "b", 20h), c = makeRun(runs, "c", 10h);
  fs::create_directory_symlink("a", runs / "latest");
  auto list = core::listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  core::PruneRequest q;
  q.keep = 1;
  q.dry_run = true;
  auto dry = core::pruneRunFolders(runs, *list, q);
  EXPECT_EQ(dry.removed, (std::vector<fs::path>{a, b}));
  EXPECT_TRUE(fs::exists(a)) << "a dry run removes nothing";
  q.dry_run = false;
  auto r = core::pruneRunFolders(runs, *list, q);
  EXPECT_EQ(r.removed, (std::vector<fs::path>{a, b}));
  EXPECT_TRUE(r.refused.empty());
  EXPECT_GT(r.freed_bytes, 0u);
  EXPECT_FALSE(fs::exists(a));
  EXPECT_FALSE(fs::exists(b));
  EXPECT_TRUE(fs::exists(c));
  EXPECT_FALSE(fs::is_symlink(runs / "latest")) << "the link to a removed run goes with it";
}

TEST(Runs, PruneOlderThanRemovesByAge) {
  const auto runs = test::freshTempDir("runs_age");
  const auto old_run = makeRun(runs, "old", 50h), new_run = makeRun(runs, "new", 1h);
  auto list = core::listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  core::PruneRequest q;
  q.older_than = std::chrono::hours(24);
  auto r = core::pruneRunFolders(runs, *list, q);
  EXPECT_EQ(r.removed, (std::vector<fs::path>{old_run}));
  EXPECT_TRUE(fs::exists(new_run));
}

// The run a running periscope writes is never removed, not even with --keep 0; the refusal
// names it. Once its writer is gone it can go.
TEST(Runs, PruneRefusesARunThatIsBeingWritten) {
  const auto runs = test::freshTempDir("runs_busy");
  const auto done = makeRun(runs, "done", 2h);
  auto writer = core::TelemetryWriter::open(runs / "busy");
  ASSERT_TRUE(writer.ok());
  auto list = core::listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_TRUE(list->back().in_use);
  core::PruneRequest q;
  q.keep = 0;
  auto r = core::pruneRunFolders(runs, *list, q);
  EXPECT_EQ(r.removed, (std::vector<fs::path>{done}));
  ASSERT_EQ(r.refused.size(), 1u);
  EXPECT_NE(r.refused[0].find("busy: being written"), std::string::npos) << r.refused[0];
  EXPECT_TRUE(fs::exists(runs / "busy" / "run.mcap"));
  writer->reset();
  auto again = core::listRunFolders(runs);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(core::pruneRunFolders(runs, *again, q).removed.size(), 1u);
}

TEST(Runs, AgesAreANumberAndAUnit) {
  EXPECT_EQ(*core::parseAge("30d"), std::chrono::seconds(30 * 86400));
  EXPECT_EQ(*core::parseAge("12h"), std::chrono::seconds(12 * 3600));
  EXPECT_EQ(*core::parseAge("90m"), std::chrono::seconds(90 * 60));
  EXPECT_EQ(*core::parseAge("5s"), std::chrono::seconds(5));
  for (const char* bad : {"", "d", "30", "3.5d", "-1d", "30w", "10000000000d"}) {
    auto r = core::parseAge(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("is not an age"), std::string::npos);
  }
}

// A 4 s headless `periscope run` with its telemetry in `$1/run`, under the limits `setup` (a
// bash line) puts on it; the run folder is copied to `out` afterwards. Exit 77: the setup could
// not be had here.
test::CliRun runUnderLimit(const std::string& name, const std::string& setup, const fs::path& out) {
  const auto dir = test::freshTempDir(name);
  const auto script = dir / "run.sh";
  std::ofstream(script) << setup << "\n"
                        << "\"$2\" run --headless --seconds 4 --engage --set audio.enabled=false "
                           "--set \"telemetry.directory=\\\"$1/run\\\"\"\n"
                           "rc=$?\ncp -r \"$1/run\" \"$3\"\nexit $rc\n";
  fs::create_directories(dir / "disk");
  return test::runCommand("bash " + script.string() + " " + (dir / "disk").string() + " " +
                          PERISCOPE_EXE + " " + out.string());
}

// Said once (the log line, and the summary's output line repeats it), naming the cause; the
// run went on to its summary, and the file reads back up to the stop.
void expectRecordingStoppedOnce(const test::CliRun& r, const fs::path& out, const char* cause) {
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::size_t said = 0;
  for (std::size_t at = 0;
       (at = r.out.find("telemetry recording stopped", at)) != std::string::npos; ++at)
    ++said;
  EXPECT_EQ(said, 2u) << r.out;
  EXPECT_NE(r.out.find(cause), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("periscope run: "), std::string::npos) << r.out;
  auto log = core::readTelemetryMcap(out / "run.mcap");
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_NE(log->table("head_pose"), nullptr);
  EXPECT_GT(log->table("head_pose")->rows.size(), 10u);
}

// The disk (a 256 KiB tmpfs, in a mount namespace of its own) fills mid-run.
TEST(RunTelemetry, ADiskThatFillsMidRunStopsTheRecordingNotTheRun) {
  const auto out = test::freshTempDir("run_enospc") / "run";
  const auto r = runUnderLimit("run_enospc_disk",
                               "if [ -z \"$IN_NS\" ]; then unshare -rm true || exit 77; IN_NS=1 "
                               "exec unshare -rm bash \"$0\" "
                               "\"$@\"; fi\n"
                               "mount -t tmpfs -o size=256k tmpfs \"$1\" || exit 77",
                               out);
  if (r.exit_code == 77) GTEST_SKIP() << "no tmpfs can be mounted here (unshare -rm): " << r.out;
  expectRecordingStoppedOnce(r, out, "the disk is full (ENOSPC)");
}

// The process may write no file over 256 KiB (ulimit -f): EFBIG, not SIGXFSZ, ends the
// recording.
TEST(RunTelemetry, AFileSizeLimitStopsTheRecordingNotTheRun) {
  const auto out = test::freshTempDir("run_efbig") / "run";
  const auto r = runUnderLimit("run_efbig_disk", "ulimit -f 256", out);
  expectRecordingStoppedOnce(r, out, "(EFBIG)");
}

}  // namespace
}  // namespace periscope::app
