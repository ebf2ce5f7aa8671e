// tests/test_runs.cpp — the runs folder (`periscope runs list | prune`, app/src/runs_folder.h):
// which folders are runs, oldest first, pruning by count and by age, and a run that is being
// written refused however it is asked for.
#include <gtest/gtest.h>

#include <fstream>

#include "app/src/runs_folder.h"
#include "core/telemetry.h"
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
  auto list = listRunFolders(runs);
  ASSERT_TRUE(list.ok()) << list.error().message;
  ASSERT_EQ(list->size(), 3u);
  EXPECT_EQ((*list)[0].path.filename(), "csv-run");
  EXPECT_EQ((*list)[1].path.filename(), "2026-12-01_10-00-00");
  EXPECT_EQ((*list)[2].path.filename(), "2026-12-02_10-00-00");
  EXPECT_TRUE((*list)[1].complete);
  EXPECT_EQ((*list)[1].mcap_files, 1u);
  EXPECT_GT((*list)[1].bytes, 100u);
  EXPECT_FALSE((*list)[1].in_use);
  EXPECT_FALSE(listRunFolders(runs / "missing").ok());
}

TEST(Runs, PruneKeepsTheNewestNAndRemovesTheLinkToARemovedRun) {
  const auto runs = test::freshTempDir("runs_keep");
  const auto a = makeRun(runs, "a", 30h), b = makeRun(runs, "b", 20h), c = makeRun(runs, "c", 10h);
  fs::create_directory_symlink("a", runs / "latest");
  auto list = listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  PruneRequest q;
  q.keep = 1;
  q.dry_run = true;
  auto dry = pruneRunFolders(runs, *list, q);
  EXPECT_EQ(dry.removed, (std::vector<fs::path>{a, b}));
  EXPECT_TRUE(fs::exists(a)) << "a dry run removes nothing";
  q.dry_run = false;
  auto r = pruneRunFolders(runs, *list, q);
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
  auto list = listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  PruneRequest q;
  q.older_than = std::chrono::hours(24);
  auto r = pruneRunFolders(runs, *list, q);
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
  auto list = listRunFolders(runs);
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_TRUE(list->back().in_use);
  PruneRequest q;
  q.keep = 0;
  auto r = pruneRunFolders(runs, *list, q);
  EXPECT_EQ(r.removed, (std::vector<fs::path>{done}));
  ASSERT_EQ(r.refused.size(), 1u);
  EXPECT_NE(r.refused[0].find("busy: being written"), std::string::npos) << r.refused[0];
  EXPECT_TRUE(fs::exists(runs / "busy" / "run.mcap"));
  writer->reset();
  auto again = listRunFolders(runs);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(pruneRunFolders(runs, *again, q).removed.size(), 1u);
}

TEST(Runs, AgesAreANumberAndAUnit) {
  EXPECT_EQ(*parseAge("30d"), std::chrono::seconds(30 * 86400));
  EXPECT_EQ(*parseAge("12h"), std::chrono::seconds(12 * 3600));
  EXPECT_EQ(*parseAge("90m"), std::chrono::seconds(90 * 60));
  EXPECT_EQ(*parseAge("5s"), std::chrono::seconds(5));
  for (const char* bad : {"", "d", "30", "3.5d", "-1d", "30w", "10000000000d"}) {
    auto r = parseAge(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("is not an age"), std::string::npos);
  }
}

}  // namespace
}  // namespace periscope::app
