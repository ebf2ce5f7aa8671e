// bench/bench_run.cpp — the goals of `periscope run` (docs/benchmarks.md) on the simulated cell:
// τ head yaw -> yaw of the displayed view with reprojection + prediction on vs off (MoveL
// timing), the EGM arm's tracking delay, and the software-added latency (mailbox -> swap).
//
// Each benchmark is one headless run (Iterations(1)); the figures are its JSON counters, the
// goals beside them (goal_* counters) so a reader of the JSON can compare without the docs.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/run_analysis.h"
#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "renderer/headless_context.h"
#include "simcell/gl_virtual_camera.h"
#include "simcell/virtual_camera.h"
#include "simcell/virtual_camera_source.h"
#include "teleop/head_mapping.h"

namespace {

namespace fs = std::filesystem;
using namespace periscope;

constexpr double kRunSeconds = 20.0;    // τ of smooth head motion needs many seconds
constexpr double kFpsRunSeconds = 6.0;  // frame rate: a steady state, not a step response

struct BenchRun {
  fs::path dir;
  app::AppConfig config;
  analysis::AnalysisResults results;
};

// One headless run of the simulated cell with `extra` overrides, analysed; nullopt (and the
// benchmark marked as failed) on any error.
std::optional<BenchRun> runCell(benchmark::State& state, const std::string& name,
                                const std::vector<std::string>& extra,
                                double seconds = kRunSeconds) {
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
                                "run.seconds=" + std::to_string(seconds),
                                "telemetry.format=\"csv\"",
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
  a.R_base_hmd = Eigen::Quaterniond(teleop::R_base_hmd());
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

// The default `periscope run --headless` on the simulated cell (60 Hz, vsync-paced), the path
// before (range 0 = 0: CPU ray-cast cell, whole mapping per pixel) and after (1: GL cell, lens
// table) side by side, at range(1) x range(2). Goals: >= 20 fps at 1920x1080, >= 45 at 960x540.
// The three generations of the default path, side by side in one run (each a 6 s headless run of
// the simulated cell, engaged): range(0) = 0 the CPU ray caster + the one-pass mapping, 1 the GL
// cell + the per-pixel lens table, 2 the GL cell + the distortion mesh (today's defaults).
// Counters: fps and frame time; cpu_ms_per_frame (process CPU over displayed frames: what the
// frame costs, nearly independent of other load); load_avg_1min at the end of the run, so a
// figure read on a busy machine says so.
void BM_HeadlessRunFps(benchmark::State& state) {
  const int path = static_cast<int>(state.range(0));
  const auto w = std::to_string(state.range(1)), h = std::to_string(state.range(2));
  static const char* const kNames[] = {"cpu_direct", "gl_table", "gl_mesh"};
  static const char* const kLabels[] = {"CPU cell + one-pass mapping", "GL cell + lens table",
                                        "GL cell + distortion mesh (default)"};
  const std::vector<std::string> extra = {
      "display.window_width_px=" + w, "display.window_height_px=" + h,
      std::string("run.virtual_camera_renderer=") + (path == 0 ? "\"cpu\"" : "\"gl\""),
      std::string("renderer.lens_table=") + (path == 0 ? "false" : "true"),
      std::string("renderer.mesh_cell_px=") + (path == 2 ? "16" : "0")};
  std::optional<BenchRun> r;
  std::clock_t cpu_ticks = 0;
  for (auto _ : state) {
    const std::clock_t cpu_start = std::clock();
    r = runCell(state, std::string("fps_") + kNames[path], extra, kFpsRunSeconds);
    cpu_ticks = std::clock() - cpu_start;
    if (!r) return;
  }
  const auto* fr = r->results.frames ? &*r->results.frames : nullptr;
  const Csv f = readCsv(r->dir / "frames.csv");
  std::vector<double> frame_ms, mtp_ms, sw_ms, gpu_ms;
  if (f.col.count("swap_ns") && f.col.count("publish_ns") && f.col.count("pose_sample_ns")) {
    const std::size_t swap = f.col.at("swap_ns"), pub = f.col.at("publish_ns"),
                      pose = f.col.at("pose_sample_ns");
    double last_swap = 0;
    for (const auto& row : f.rows) {
      if (last_swap > 0) frame_ms.push_back((row[swap] - last_swap) / 1e6);
      last_swap = row[swap];
      if (row[pose] > 0) mtp_ms.push_back((row[swap] - row[pose]) / 1e6);
      if (row[pub] > 0) sw_ms.push_back((row[swap] - row[pub]) / 1e6);
      if (f.col.count("gpu_ms") && row[f.col.at("gpu_ms")] > 0)
        gpu_ms.push_back(row[f.col.at("gpu_ms")]);
    }
  }
  const auto frame = analysis::makeDistribution("frame", "ms", frame_ms);
  const auto mtp = analysis::makeDistribution("mtp", "ms", mtp_ms);
  const auto sw = analysis::makeDistribution("sw", "ms", sw_ms);
  const auto gpu = analysis::makeDistribution("gpu", "ms", gpu_ms);
  state.counters["fps"] = frame.mean > 0 ? 1e3 / frame.mean : 0;
  state.counters["frame_p50_ms"] = frame.p50;
  state.counters["mtp_p50_ms"] = mtp.p50;
  state.counters["sw_added_p99_ms"] = sw.p99;
  state.counters["gpu_pass_p50_ms"] = gpu.p50;
  if (fr) state.counters["frames"] = static_cast<double>(fr->frame_count);
  // The analysis after the run is in the CPU time too; it is small next to 6 s of rendering.
  if (!frame_ms.empty())
    state.counters["cpu_ms_per_frame"] = 1e3 * static_cast<double>(cpu_ticks) / CLOCKS_PER_SEC /
                                         static_cast<double>(frame_ms.size() + 1);
  double load[1] = {-1};
  if (::getloadavg(load, 1) == 1) state.counters["load_avg_1min"] = load[0];
  state.counters["goal_fps"] = state.range(1) >= 1920 ? 20.0 : 45.0;
  state.SetLabel(kLabels[path]);
  fs::remove_all(r->dir);
}

// The simulated cell alone: CPU ray caster (range 0 = 0) vs GL (1), per frame, at range(1)
// percent of 640x480 per eye. The GL one includes the read back into the BGR8 frame.
void BM_CellRender(benchmark::State& state) {
  const bool gl = state.range(0) != 0;
  const auto cal = core::scaledCalibration(core::approximateOvrvisionCalibration(),
                                           static_cast<double>(state.range(1)) / 100.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical axes, looking along base +x
  T = Eigen::Translation3d(300, 0, 700) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()) * T;
  core::StereoFrame frame;
  if (!gl) {
    simcell::VirtualCamera cam(cal, simcell::defaultCellScene());
    for (auto _ : state) cam.render(T, frame);
    state.SetLabel("CPU ray caster, 1 thread");
    return;
  }
  auto ctx = renderer::HeadlessContext::create();
  if (!ctx) {
    state.SkipWithError(ctx.error().message.c_str());
    return;
  }
  // PERISCOPE_SHADER_DIR: try shader edits without rebuilding.
  const char* shader_dir = std::getenv("PERISCOPE_SHADER_DIR");
  auto cam = simcell::GlVirtualCamera::create(cal, simcell::defaultCellScene(),
                                              shader_dir ? shader_dir : "");
  if (!cam) {
    state.SkipWithError(cam.error().message.c_str());
    return;
  }
  for (auto _ : state) (*cam)->render(T, frame);
  state.SetLabel("GL: " + (*ctx)->description());
}

BENCHMARK(BM_CellRender)
    ->ArgsProduct({{0, 1}, {50, 100}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()  // llvmpipe draws on its own threads: count them
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_HeadlessRunFps)
    ->ArgsProduct({{0, 1, 2}, {1920}, {1080}})
    ->ArgsProduct({{0, 1, 2}, {960}, {540}})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();
BENCHMARK(BM_ViewDelayMoveLReprojectionOn)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_ViewDelayMoveLReprojectionOff)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_EgmArmTrackingDelay)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SoftwareAddedLatency)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
