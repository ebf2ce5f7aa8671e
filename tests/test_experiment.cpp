// tests/test_experiment.cpp — `periscope experiment`: the grid, and a tiny grid run end to end
// (two headless runs of the simulated cell, analysed and tabled).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "analysis/experiment_grid.h"
#include "app/src/experiment/experiment_runner.h"
#include "test_support.h"

namespace periscope::app::experiment {
namespace {

std::vector<std::string> lines(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

TEST(ExperimentGrid, TheFullGridIsMoveLTimesZonesPlusEgm) {
  auto grid = experimentGrid(GridChoice{});
  ASSERT_TRUE(grid.ok()) << grid.error().message;
  // rapid: 2 zones x 4 horizons x 2 reprojection; egm (no zone): 4 x 2.
  EXPECT_EQ(grid->size(), 16u + 8u);
  std::set<std::string> names;
  for (const auto& s : *grid) names.insert(s.name());
  EXPECT_EQ(names.size(), grid->size()) << "every run needs its own folder";
}

TEST(ExperimentGrid, SettingsBecomeConfigOverrides) {
  const ExperimentSetting off{robotlink::SimProtocol::kRapid, "z10", 0, false};
  const auto o = off.overrides();
  auto has = [&](const std::vector<std::string>& v, const std::string& k) {
    return std::find(v.begin(), v.end(), k) != v.end();
  };
  EXPECT_TRUE(has(o, "robot.sim.protocol=rapid"));
  EXPECT_TRUE(has(o, "robot.sim.movel_zone=z10"));
  EXPECT_TRUE(has(o, "run.prediction=false"));
  EXPECT_TRUE(has(o, "run.reprojection=false"));
  const ExperimentSetting egm{robotlink::SimProtocol::kEgm, "-", 95, true};
  const auto e = egm.overrides();
  EXPECT_TRUE(has(e, "robot.sim.protocol=egm"));
  EXPECT_TRUE(has(e, "prediction.horizon_ms=95"));
  EXPECT_TRUE(has(e, "run.prediction=true"));
  for (const auto& k : e) EXPECT_EQ(k.find("movel_zone"), std::string::npos) << "EGM has no zone";
}

TEST(ExperimentGrid, BadChoicesNameTheValue) {
  GridChoice c;
  c.robots = {"moveabsj"};
  auto g = experimentGrid(c);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("'moveabsj'"), std::string::npos) << g.error().message;
  c = {};
  c.zones = {"z7"};
  g = experimentGrid(c);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("'z7'"), std::string::npos) << g.error().message;
  c = {};
  c.predictions_ms = {150};
  g = experimentGrid(c);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("150"), std::string::npos) << g.error().message;
  c = {};
  c.reprojections.clear();
  EXPECT_FALSE(experimentGrid(c).ok());
}

// Two settings (MoveL, zone fine, no prediction, reprojection on vs off), 3 s each, into a
// folder given relative to the current directory.
TEST(Experiment, TinyGridWritesOneRowPerSetting) {
  const std::filesystem::path dir("periscope_test_experiment_" + std::to_string(::getpid()));
  ASSERT_TRUE(dir.is_relative());
  std::filesystem::remove_all(dir);
  GridChoice c;
  c.robots = {"rapid"};
  c.zones = {"fine"};
  c.predictions_ms = {0};
  c.reprojections = {true, false};
  auto grid = experimentGrid(c);
  ASSERT_TRUE(grid.ok());
  ASSERT_EQ(grid->size(), 2u);
  ExperimentOptions o;
  o.seconds_per_run = 3.0;
  o.out_dir = dir;
  int progress = 0;
  o.on_row = [&](const ExperimentRow&) { ++progress; };
  // Progress inside each run: (index, elapsed_s), about once a second of run time.
  std::vector<std::pair<std::size_t, double>> ticks;
  o.on_progress = [&](const ExperimentSetting&, std::size_t index, double elapsed_s,
                      double total_s) {
    EXPECT_EQ(total_s, 3.0);
    ticks.emplace_back(index, elapsed_s);
  };
  auto out = runExperiment(*grid, o);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(progress, 2);
  ASSERT_EQ(out->rows.size(), 2u);
  EXPECT_TRUE(out->markdown.is_absolute()) << out->markdown;
  for (std::size_t run = 0; run < 2; ++run) {
    SCOPED_TRACE(run);
    std::vector<double> elapsed;
    for (const auto& [index, e] : ticks)
      if (index == run) elapsed.push_back(e);
    ASSERT_GE(elapsed.size(), 2u) << "at the start and at least once more";
    EXPECT_EQ(elapsed.front(), 0.0);
    EXPECT_TRUE(std::is_sorted(elapsed.begin(), elapsed.end()));
    EXPECT_GE(elapsed.back(), 1.0);
    EXPECT_LE(elapsed.back(), 3.0);
  }

  ASSERT_TRUE(std::filesystem::exists(out->markdown));
  ASSERT_TRUE(std::filesystem::exists(out->csv));
  const auto csv = lines(out->csv);
  ASSERT_EQ(csv.size(), 3u) << "header + one line per setting";
  EXPECT_EQ(csv[0].rfind("setting,robot,zone,prediction_ms,reprojection_flag", 0), 0u);
  const auto md = lines(out->markdown);
  int md_rows = 0;
  for (const auto& l : md)
    if (l.rfind("| rapid_fine_p0_", 0) == 0) ++md_rows;
  EXPECT_EQ(md_rows, 2);

  for (const auto& r : out->rows) {
    SCOPED_TRACE(r.setting.name());
    EXPECT_TRUE(std::filesystem::exists(dir / r.setting.name() / "run.mcap"));  // its telemetry
    EXPECT_TRUE(r.note.empty()) << r.note;
    EXPECT_GT(r.frames, 5u) << "the display kept refreshing (slowly on a loaded machine)";
    EXPECT_GT(r.psi_total, 0.0) << "the arm cannot follow a moving head exactly";
    EXPECT_GT(r.mtp_p50_ms, 0.0);
    EXPECT_LT(r.mtp_p50_ms, 1000.0);
    EXPECT_GE(r.mtp_p99_ms, r.mtp_p50_ms);
    EXPECT_GT(r.g2g_p50_ms, 0.0);
    // No τ checks: 3 s of smooth head motion are too few independent samples for a
    // trustworthy delay (the analysis says so, or finds one on a near-still axis).
  }
  // Without reprojection the view is the camera's, lagging like the arm; with it the view
  // follows the head's own orientation: less area between head and view.
  const auto& on = out->rows[0];
  const auto& off = out->rows[1];
  ASSERT_TRUE(on.setting.reprojection);
  EXPECT_GT(off.psi_view, 0.0);
  EXPECT_LT(on.psi_view, off.psi_view);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace periscope::app::experiment
