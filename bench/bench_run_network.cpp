// bench/bench_run_network.cpp — rotational motion-to-photon with reprojection, local against
// networked, in one benchmark run (docs/network.md): the same head motion drives a headless
// `periscope run` on the simulated cell (virtual camera, embedded controller) and then the
// two-machine setup in miniature on loopback (`periscope robot-node` in a child process, the
// headset's `periscope run --camera network --robot egm|rapid` in this one).
//
// Per run: τ(head yaw -> displayed view yaw), the displayed frames' glass-to-glass (capture ->
// swap) and the camera path's own delay (capture -> mailbox); networked also the error of the
// headset's camera pose at capture against the pose the node rendered the frame from. The
// headline: Δτ (networked − local) within 2 ms while glass-to-glass grows by what the network
// path adds.
//
// Environment: PERISCOPE_BENCH_CODEC (jpeg; raw, h264), PERISCOPE_BENCH_ROBOT (egm; rapid: the
// arm pose comes in each RAPID ack, one per command, instead of EGM's 4 ms feedback),
// PERISCOPE_BENCH_SEED (1: the synthetic head's seed), PERISCOPE_BENCH_RUN_S (20 s per run),
// PERISCOPE_BENCH_PAIRS.
#include <benchmark/benchmark.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <thread>

#include "analysis/log_readers.h"
#include "analysis/run_analysis.h"
#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "core/pose_history.h"
#include "loopback_ports.h"
#include "teleop/head_mapping.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using namespace periscope;

std::string envText(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

double envNumber(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

// What one run measured; a τ is empty when the analysis found no reliable delay.
struct RunFigures {
  std::optional<double> tau_view_yaw_ms;
  std::optional<double> tau_robot_yaw_ms;
  double g2g_p50_ms = -1, g2g_p95_ms = -1;
  double capture_to_mailbox_p50_ms = -1;
  double frames_with_capture_pose = 0;  // fraction of camera frames reprojected from a pose
  double frames = 0;
  double fps = 0;             // displayed frames per second of the run
  double load_avg_1min = -1;  // at the end of the run: the machine is shared
  // Networked: the headset's camera pose at capture (its arm history) against the pose the
  // node rendered the frame from, p50 / p95 in degrees; -1 without the node's log.
  double pose_error_p50_deg = -1, pose_error_p95_deg = -1;
};

std::optional<double> yawTauMs(const analysis::AnalysisResults& r, std::string_view prefix) {
  for (const auto& t : r.tracking) {
    if (t.title.rfind(prefix, 0) != 0) continue;
    const auto& d = t.delay[static_cast<std::size_t>(analysis::Axis::kYaw)];
    if (d.reliable) return d.delay_s * 1e3;
  }
  return std::nullopt;
}

// The fraction of displayed camera frames whose reprojection had the camera's pose at capture
// (frames.csv robot_pose_ns set: the arm's history covered the capture time).
void capturePoseFigures(const fs::path& frames_csv, RunFigures& out) {
  const auto frames = analysis::readFramesCsv(frames_csv);
  if (!frames || frames->camera_seq_index.empty() || frames->robot_pose_ns.empty()) return;
  std::size_t shown = 0, posed = 0;
  for (std::size_t i = 0; i < frames->camera_seq_index.size(); ++i) {
    if (frames->camera_seq_index[i] < 0) continue;
    ++shown;
    if (frames->robot_pose_ns[i] != 0) ++posed;
  }
  out.frames_with_capture_pose = shown ? static_cast<double>(posed) / shown : 0;
}

// The headset's pose at capture (robot_state.csv, the arm history reprojection reads, at each
// shown frame's capture_ns) against the node's log of the pose each frame was rendered from,
// matched by capture time within the shared clock's 1 ms.
void poseErrorFigures(const fs::path& dir, const fs::path& truth_csv, RunFigures& out) {
  auto arm = analysis::readTelemetryPoses(dir / "robot_state.csv");
  auto truth = analysis::readTelemetryPoses(truth_csv);
  if (!arm || !truth || arm->poses.empty()) return;
  core::PoseHistory history(arm->poses.size() + 2);
  for (const auto& p : arm->poses) history.push(p);
  auto frames = analysis::readFramesCsv(dir / "frames.csv");
  if (!frames) return;
  std::vector<double> error_deg;
  const auto& v = truth->poses;
  for (const core::TimestampNs capture_ns : frames->capture_ns) {
    if (capture_ns == 0) continue;
    auto it =
        std::lower_bound(v.begin(), v.end(), capture_ns - core::kNsPerMs,
                         [](const core::Pose& p, core::TimestampNs t) { return p.time_ns < t; });
    if (it == v.end() || it->time_ns > capture_ns + core::kNsPerMs) continue;
    const auto est = history.at(capture_ns, 200 * core::kNsPerMs);
    if (est) error_deg.push_back(core::radToDeg(it->orientation.angularDistance(est->orientation)));
  }
  const auto d = analysis::makeDistribution("pose error", "deg", error_deg);
  if (d.samples.empty()) return;
  out.pose_error_p50_deg = d.p50;
  out.pose_error_p95_deg = d.p95;
}

const analysis::Distribution* stage(const std::vector<analysis::Distribution>& stages,
                                    std::string_view name) {
  for (const auto& d : stages)
    if (d.name == name) return &d;
  return nullptr;
}

// The settings both runs share: display, head motion, prediction and reprojection, the arm's
// protocol, the camera's size and rate.
std::vector<std::string> sharedKeys(const fs::path& dir, double seconds,
                                    const std::string& protocol) {
  return {"display.mode=headless",
          "display.window_width_px=960",
          "display.window_height_px=540",
          "audio.enabled=false",
          "pose.source=\"synthetic\"",
          "pose.synthetic_seed=" +
              std::to_string(static_cast<long long>(envNumber("PERISCOPE_BENCH_SEED", 1))),
          "run.reprojection=true",
          "run.prediction=true",
          "run.virtual_camera_fps_hz=60",
          "camera.width_px=640",  // the virtual camera at its default scale
          "camera.height_px=240",
          "robot.sim.protocol=\"" + protocol + "\"",
          "run.seconds=" + std::to_string(seconds),
          "telemetry.format=\"csv\"",
          "telemetry.directory=\"" + dir.string() + "\""};
}

// One headless run with `keys`, engaged on its first frame (as the operator's E key, or with a
// real link's hold-to-run by holding the enable: a real link refuses run.engage_at_start),
// analysed into `out`. An error message, or empty.
std::string runHeadset(const std::vector<std::string>& keys, const fs::path& dir, RunFigures& out) {
  auto loaded = app::loadAppConfig(std::nullopt, keys);
  if (!loaded) return loaded.error().message;
  bool engaged = false;
  app::run::RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, app::run::RunControl& control) {
    if (engaged) return;
    control.command(loaded->config.robot.mode == robotlink::RobotMode::kSim
                        ? teleop::OperatorCommand::kEngage
                        : teleop::OperatorCommand::kEnableHold);
    engaged = true;
  };
  auto summary = app::run::runPeriscope(loaded->config, hooks);
  if (!summary) return summary.error().message;
  analysis::AnalyzeOptions a;
  a.R_base_hmd = Eigen::Quaterniond(teleop::R_base_hmd());
  const std::array<fs::path, 1> inputs{dir};
  auto r = analysis::analyzeInputs(inputs, a);
  if (!r) return r.error().message;
  out.tau_view_yaw_ms = yawTauMs(*r, "head vs displayed view");
  out.tau_robot_yaw_ms = yawTauMs(*r, "head vs robot");
  if (r->frames) {
    if (const auto* g = stage(r->frames->stages, "glass-to-glass")) {
      out.g2g_p50_ms = g->p50;
      out.g2g_p95_ms = g->p95;
    }
    out.frames = static_cast<double>(r->frames->frame_count);
    out.fps = summary->seconds > 0 ? out.frames / summary->seconds : 0;
  }
  if (r->capture)
    if (const auto* c = stage(r->capture->stages, "capture to mailbox"))
      out.capture_to_mailbox_p50_ms = c->p50;
  capturePoseFigures(dir / "frames.csv", out);
  double load[1] = {-1};
  if (::getloadavg(load, 1) == 1) out.load_avg_1min = load[0];
  return {};
}

std::string runLocal(double seconds, const std::string& protocol, const fs::path& dir,
                     RunFigures& out) {
  auto keys = sharedKeys(dir, seconds, protocol);
  keys.insert(keys.end(), {"robot.mode=\"sim\"", "camera.source=\"virtual\""});
  return runHeadset(keys, dir, out);
}

// The node in a child process for the headset's run and a margin; the headset in this one.
std::string runNetworked(double seconds, const std::string& protocol, const std::string& codec,
                         const fs::path& dir, RunFigures& out) {
  test::LoopbackPortSet ports;
  const int video = ports.take(SOCK_DGRAM, true), node = ports.take(SOCK_DGRAM, true),
            clock = ports.take(SOCK_DGRAM), rapid = ports.take(SOCK_STREAM),
            egm = ports.take(SOCK_DGRAM);
  if (!(video && node && clock && rapid && egm)) return "no free loopback port";
  const std::vector<std::string> link = {
      "network.headset_address=\"127.0.0.1\"",
      "network.node_address=\"127.0.0.1\"",
      "network.video_port=" + std::to_string(video),
      "network.node_video_port=" + std::to_string(node),
      "network.clock_port=" + std::to_string(clock),
      "network.video_codec=\"" + codec + "\"",
      "network.audio_codec=\"off\"",  // its default ports are fixed
      "robot.rapid_port=" + std::to_string(rapid),
      "robot.egm_port=" + std::to_string(egm)};
  auto keys = sharedKeys(dir, seconds, protocol);
  keys.insert(keys.end(), link.begin(), link.end());
  const fs::path truth_csv = dir.string() + "_node_camera_pose.csv";
  // --seconds only caps a stuck run: the node is stopped once the headset's run is over.
  std::string node_args = "robot-node --camera virtual --camera-pose-log '" + truth_csv.string() +
                          "' --seconds " + std::to_string(static_cast<int>(seconds) + 60);
  for (const auto& k : keys)
    if (k.rfind("telemetry.", 0) != 0 && k.rfind("display.", 0) != 0)
      node_args += " --set '" + k + "'";
  ports.release();  // the node binds them now
  test::BackgroundCommand node_process(test::periscopeCommand(node_args));
  // Its ready line comes once it serves its controller and clock.
  if (!node_process.waitForOutput("robot-node: camera "))
    return "robot-node did not start: " + node_process.output();
  keys.insert(keys.end(), {"robot.mode=\"" + protocol + "\"", "robot.address=\"127.0.0.1\"",
                           "camera.source=\"network\""});
  std::string error = runHeadset(keys, dir, out);
  node_process.stop();
  const test::CliRun node_run = node_process.wait();
  if (error.empty() && node_run.exit_code != 0)
    error = "robot-node exited " + std::to_string(node_run.exit_code) + ": " + node_run.out;
  if (error.empty()) poseErrorFigures(dir, truth_csv, out);
  return error;
}

// -1 marks a figure a run did not have; it must not pull a mean towards -1.
std::optional<double> measured(double v) {
  return v >= 0 ? std::optional(v) : std::nullopt;
}

// The mean over the pairs' runs of one figure (those that have it); NaN-free: -1e9 if none.
double meanOf(const std::vector<RunFigures>& runs,
              std::optional<double> (*figure)(const RunFigures&)) {
  double sum = 0;
  int n = 0;
  for (const auto& r : runs)
    if (auto v = figure(r)) sum += *v, ++n;
  return n ? sum / n : -1e9;
}

void report(benchmark::State& state, const std::string& prefix,
            const std::vector<RunFigures>& runs) {
  using F = const RunFigures&;
  const auto add = [&](const char* name, std::optional<double> (*figure)(F)) {
    state.counters[prefix + name] = meanOf(runs, figure);
  };
  add("tau_view_yaw_ms", [](F f) { return f.tau_view_yaw_ms; });
  add("tau_robot_yaw_ms", [](F f) { return f.tau_robot_yaw_ms; });
  add("g2g_p50_ms", [](F f) { return measured(f.g2g_p50_ms); });
  add("g2g_p95_ms", [](F f) { return measured(f.g2g_p95_ms); });
  add("capture_to_mailbox_p50_ms", [](F f) { return measured(f.capture_to_mailbox_p50_ms); });
  add("capture_pose_fraction", [](F f) { return std::optional(f.frames_with_capture_pose); });
  add("fps", [](F f) { return std::optional(f.fps); });
  add("load_avg_1min", [](F f) { return measured(f.load_avg_1min); });
  if (prefix == "net_") {
    add("pose_at_capture_error_p50_deg", [](F f) { return measured(f.pose_error_p50_deg); });
    add("pose_at_capture_error_p95_deg", [](F f) { return measured(f.pose_error_p95_deg); });
  }
  double reliable = 0;
  for (const auto& r : runs) reliable += r.tau_view_yaw_ms ? 1 : 0;
  state.counters[prefix + "tau_view_yaw_reliable_runs"] = reliable;
}

// PERISCOPE_BENCH_PAIRS pairs (2) of runs, local and networked, same settings and head motion;
// the order alternates so that a drift in the machine's load favours neither. Counters: the
// mean over the runs of each figure, each pair's τ and fps, and the mean, median and largest
// |Δτ| over the pairs. Goals: |Δτ view yaw| <= 2 ms; Δ glass-to-glass p50 about the network
// path's own added delay (Δ capture -> mailbox p50).
void BM_RotationalMotionToPhotonLocalVsNetworked(benchmark::State& state) {
  const std::string codec = envText("PERISCOPE_BENCH_CODEC", "jpeg");
  const std::string protocol = envText("PERISCOPE_BENCH_ROBOT", "egm");
  const double seconds = envNumber("PERISCOPE_BENCH_RUN_S", 20);
  const int pairs = std::max(1, static_cast<int>(envNumber("PERISCOPE_BENCH_PAIRS", 2)));
  const fs::path root = test::freshTempDir("bench_run_network");
  std::vector<RunFigures> local(pairs), net(pairs);
  for (auto _ : state) {
    for (int i = 0; i < pairs; ++i) {
      const auto tag = std::to_string(i);
      for (int k = 0; k < 2; ++k) {
        const bool networked = (k == 1) == (i % 2 == 0);
        const std::string e =
            networked ? runNetworked(seconds, protocol, codec, root / ("networked" + tag), net[i])
                      : runLocal(seconds, protocol, root / ("local" + tag), local[i]);
        if (!e.empty()) {
          state.SkipWithError(((networked ? "networked run: " : "local run: ") + e).c_str());
          return;
        }
      }
    }
  }
  report(state, "local_", local);
  report(state, "net_", net);
  std::vector<double> deltas;
  for (int i = 0; i < pairs; ++i) {
    const std::string pair = "_pair" + std::to_string(i);
    if (local[i].tau_view_yaw_ms)
      state.counters["local_tau_view_yaw_ms" + pair] = *local[i].tau_view_yaw_ms;
    if (net[i].tau_view_yaw_ms)
      state.counters["net_tau_view_yaw_ms" + pair] = *net[i].tau_view_yaw_ms;
    state.counters["local_fps" + pair] = local[i].fps;
    state.counters["net_fps" + pair] = net[i].fps;
    if (!local[i].tau_view_yaw_ms || !net[i].tau_view_yaw_ms) continue;
    deltas.push_back(*net[i].tau_view_yaw_ms - *local[i].tau_view_yaw_ms);
    state.counters["delta_tau_view_yaw_ms" + pair] = deltas.back();
  }
  const auto d = analysis::makeDistribution("delta tau", "ms", deltas);
  state.counters["delta_tau_view_yaw_ms"] = deltas.empty() ? -1e9 : d.mean;
  state.counters["delta_tau_view_yaw_median_ms"] = deltas.empty() ? -1e9 : d.p50;
  double largest = 0;
  for (double v : deltas) largest = std::max(largest, std::abs(v));
  state.counters["max_abs_delta_tau_view_yaw_ms"] = deltas.empty() ? -1e9 : largest;
  state.counters["pairs_compared"] = static_cast<double>(deltas.size());
  state.counters["goal_abs_delta_tau_view_yaw_ms"] = 2.0;
  using F = const RunFigures&;
  const auto g2g = [](F f) { return measured(f.g2g_p50_ms); };
  const auto added = [](F f) { return measured(f.capture_to_mailbox_p50_ms); };
  state.counters["delta_g2g_p50_ms"] = meanOf(net, g2g) - meanOf(local, g2g);
  state.counters["network_added_p50_ms"] = meanOf(net, added) - meanOf(local, added);
  state.SetLabel(codec + ", " + protocol + ", seed " + envText("PERISCOPE_BENCH_SEED", "1") + ", " +
                 std::to_string(pairs) + " pairs of " + std::to_string(static_cast<int>(seconds)) +
                 " s");
}
BENCHMARK(BM_RotationalMotionToPhotonLocalVsNetworked)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
