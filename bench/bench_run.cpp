// bench/bench_run.cpp — the goals of `periscope run` (issue 8) measured on the simulated cell:
// τ head yaw -> yaw of the displayed view with reprojection + prediction on vs off (MoveL
// timing), the EGM arm's tracking delay, and the software-added latency (mailbox -> swap).
//
// Each benchmark is one headless run (Iterations(1)); the figures are its JSON counters, the
// goals beside them (goal_* counters) so a reader of the JSON can compare without the issue.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/run_analysis.h"
#include "app/app_config.h"
#include "app/run/run_session.h"
#include "robotlink/head_mapping.h"

namespace {

namespace fs = std::filesystem;
using namespace periscope;

constexpr double kRunSeconds = 20.0;  // τ of smooth head motion needs many seconds

struct BenchRun {
  fs::path dir;
  app::AppConfig config;
  analysis::AnalysisResults results;
};

// One headless run of the simulated cell with `extra` overrides, analysed; nullopt (and the
// benchmark marked as failed) on any error.
std::optional<BenchRun> runCell(benchmark::State& state, const std::string& name,
                                const std::vector<std::string>& extra) {
  BenchRun r;
  r.dir = fs::temp_directory_path() /
          ("periscope_bench_run_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(r.dir);
  fs::create_directories(r.dir);
  std::vector<std::string> o = {"display.mode=headless",
                                "display.window_width_px=960",
                                "display.window_height_px=540",
                                "audio.enabled=false",
                                "run.engage_at_start=true",
                                "robot.mode=sim",
                                "run.seconds=" + std::to_string(kRunSeconds),
                                "telemetry.directory=\"" + r.dir.string() + "\""};
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = app::loadAppConfig(std::nullopt, o);
  if (!loaded) {
    state.SkipWithError(loaded.error().message.c_str());
    return std::nullopt;
  }
  r.config = loaded->config;
  auto summary = app::run::runPeriscope(r.config);
  if (!summary) {
    state.SkipWithError(summary.error().message.c_str());
    return std::nullopt;
  }
  analysis::AnalyzeOptions a;
  a.R_base_hmd = Eigen::Quaterniond(robotlink::R_base_hmd());
  const std::array<fs::path, 1> inputs{r.dir};
  auto results = analysis::analyzeInputs(inputs, a);
  if (!results) {
    state.SkipWithError(results.error().message.c_str());
    return std::nullopt;
  }
  r.results = std::move(*results);
  return r;
}

const analysis::TrackingResult* tracking(const BenchRun& r, std::string_view prefix) {
  for (const auto& t : r.results.tracking)
    if (t.title.rfind(prefix, 0) == 0) return &t;
  return nullptr;
}

// τ in ms (median of reliable axes, or one axis); -1 when there is no reliable delay.
double tauMs(const analysis::TrackingResult* t, int axis = -1) {
  if (!t) return -1;
  if (axis >= 0) {
    const auto& d = t->delay[static_cast<std::size_t>(axis)];
    return d.reliable ? d.delay_s * 1e3 : -1;
  }
  return t->reliable_axes ? t->tau_median_reliable_s * 1e3 : -1;
}

void viewDelay(benchmark::State& state, bool on) {
  const std::vector<std::string> extra =
      on ? std::vector<std::string>{"robot.sim.protocol=rapid", "run.reprojection=true",
                                    "run.prediction=true"}
         : std::vector<std::string>{"robot.sim.protocol=rapid", "run.reprojection=false",
                                    "run.prediction=false"};
  std::optional<BenchRun> r;
  for (auto _ : state) r = runCell(state, on ? "view_on" : "view_off", extra);
  if (!r) return;
  const auto* view = tracking(*r, "head vs displayed view");
  const auto* robot = tracking(*r, "head vs robot");
  state.counters["tau_head_view_yaw_ms"] = tauMs(view, static_cast<int>(analysis::Axis::kYaw));
  state.counters["tau_head_view_ms"] = tauMs(view);
  state.counters["tau_head_robot_ms"] = tauMs(robot);
  state.counters["goal_tau_view_yaw_ms"] = on ? 20.0 : 100.0;  // on: at most; off: more than
  state.counters["horizon_ms"] = on ? r->config.prediction.horizon_ms : 0.0;
  fs::remove_all(r->dir);
}

// MoveL (zone fine), reprojection and prediction on: goal τ(head yaw -> view yaw) <= 20 ms.
void BM_ViewDelayMoveLReprojectionOn(benchmark::State& state) {
  viewDelay(state, true);
}
// The same with both off: the view is the camera's, goal-comparison > 100 ms.
void BM_ViewDelayMoveLReprojectionOff(benchmark::State& state) {
  viewDelay(state, false);
}

// EGM, no prediction: the arm's own tracking delay, goal <= 40 ms; target -> state too.
void BM_EgmArmTrackingDelay(benchmark::State& state) {
  std::optional<BenchRun> r;
  for (auto _ : state)
    r = runCell(state, "egm", {"robot.sim.protocol=egm", "run.prediction=false"});
  if (!r) return;
  state.counters["tau_head_robot_ms"] = tauMs(tracking(*r, "head vs robot"));
  state.counters["tau_head_robot_yaw_ms"] =
      tauMs(tracking(*r, "head vs robot"), static_cast<int>(analysis::Axis::kYaw));
  state.counters["tau_target_robot_ms"] = tauMs(tracking(*r, "robot target vs actual"));
  state.counters["goal_tau_head_robot_ms"] = 40.0;
  fs::remove_all(r->dir);
}

// frames.csv columns by name; rows of numbers.
struct Csv {
  std::map<std::string, std::size_t> col;
  std::vector<std::vector<double>> rows;
};
Csv readCsv(const fs::path& file) {
  Csv c;
  std::ifstream in(file);
  std::string line, cell;
  bool header = true;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> row;
    std::size_t i = 0;
    while (std::getline(ss, cell, ',')) {
      if (header)
        c.col[cell] = i++;
      else
        row.push_back(std::strtod(cell.c_str(), nullptr));
    }
    if (!header) c.rows.push_back(std::move(row));
    header = false;
  }
  return c;
}

// Software-added latency: a camera frame entering the mailbox -> the swap that first shows it
// (frames.csv publish_ns, swap_ns). Goal: p99 <= one display period + 2 ms. Also over every
// displayed frame (a frame shown again while no newer one came counts its age again).
void BM_SoftwareAddedLatency(benchmark::State& state) {
  std::optional<BenchRun> r;
  for (auto _ : state) r = runCell(state, "sw", {"robot.sim.protocol=rapid"});
  if (!r) return;
  const Csv f = readCsv(r->dir / "frames.csv");
  if (!f.col.count("publish_ns") || !f.col.count("swap_ns") || !f.col.count("camera_seq_index")) {
    state.SkipWithError("frames.csv lacks publish_ns, swap_ns or camera_seq_index");
    return;
  }
  const std::size_t pub = f.col.at("publish_ns"), swap = f.col.at("swap_ns"),
                    seq = f.col.at("camera_seq_index");
  std::vector<double> first, all;
  double last_seq = -1;
  for (const auto& row : f.rows) {
    if (row[seq] < 0 || row[pub] == 0) continue;
    const double ms = (row[swap] - row[pub]) / 1e6;
    all.push_back(ms);
    if (row[seq] != last_seq) first.push_back(ms);
    last_seq = row[seq];
  }
  const auto d_first = analysis::makeDistribution("first", "ms", first);
  const auto d_all = analysis::makeDistribution("all", "ms", all);
  const double period_ms = 1e3 / r->config.display.refresh_hz;
  state.counters["sw_added_p50_ms"] = d_first.p50;
  state.counters["sw_added_p99_ms"] = d_first.p99;
  state.counters["sw_added_max_ms"] = d_first.max;
  state.counters["sw_added_all_frames_p99_ms"] = d_all.p99;
  state.counters["display_period_ms"] = period_ms;
  state.counters["goal_sw_added_p99_ms"] = period_ms + 2.0;
  state.counters["camera_frames_shown"] = static_cast<double>(first.size());
  if (r->results.frames) {
    state.counters["late_frames"] = static_cast<double>(r->results.frames->late_frames);
    state.counters["frames"] = static_cast<double>(r->results.frames->frame_count);
  }
  fs::remove_all(r->dir);
}

BENCHMARK(BM_ViewDelayMoveLReprojectionOn)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_ViewDelayMoveLReprojectionOff)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_EgmArmTrackingDelay)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SoftwareAddedLatency)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
