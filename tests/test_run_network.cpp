// tests/test_run_network.cpp — the two-machine setup in miniature, on loopback: `periscope
// robot-node` (virtual camera + embedded virtual controller) in a child process, `periscope run
// --camera network --robot rapid` in this one. The displayed image is read back and its frame
// code must name the capture telemetry says was shown (the end-to-end check, through the
// network), and the shared clock must be followed.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "analysis/log_readers.h"
#include "analysis/run_analysis.h"
#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "capture/frame_code.h"
#include "core/pose_history.h"
#include "loopback_ports.h"
#include "teleop/head_mapping.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

// What robot-node logs once its clock and controller are served and its camera has started:
// from then on a headset can connect.
constexpr std::string_view kNodeReady = "robot-node: camera ";

std::vector<std::string> networkKeys(int video_port, int node_port, int clock_port,
                                     const std::string& codec) {
  return {"network.headset_address=\"127.0.0.1\"", "network.node_address=\"127.0.0.1\"",
          "network.video_port=" + std::to_string(video_port),
          "network.node_video_port=" + std::to_string(node_port),
          "network.clock_port=" + std::to_string(clock_port),
          "network.video_codec=\"" + codec + "\"", "network.jitter_buffer_ms=20",
          // Video only: the microphone's default ports are fixed, and two of these tests may
          // run at once (ctest -j); the audio path has its own tests.
          "network.audio_codec=\"off\"",
          // The virtual camera at its default scale: 640x240 frames.
          "camera.width_px=640", "camera.height_px=240"};
}

// transport "srt": the passphrase comes from the environment (inherited by the node) and
// must appear in no output, log or file of the run.
void expectSimulatedCellOverTheNetwork(const std::string& codec,
                                       const std::string& transport = "rtp") {
  const std::string passphrase = "e2e-srt-passphrase-5b1d";
  std::ostringstream own_log;
  auto own_sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(own_log);
  if (transport == "srt") {
    ::setenv("PERISCOPE_SRT_PASSPHRASE", passphrase.c_str(), 1);
    spdlog::default_logger()->sinks().push_back(own_sink);
  }
  struct Cleanup {
    std::shared_ptr<spdlog::sinks::sink> sink;
    ~Cleanup() {
      ::unsetenv("PERISCOPE_SRT_PASSPHRASE");
      auto& sinks = spdlog::default_logger()->sinks();
      sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
    }
  } cleanup{own_sink};
  test::LoopbackPortSet ports;
  const int video = ports.take(SOCK_DGRAM, true), node = ports.take(SOCK_DGRAM, true),
            clock = ports.take(SOCK_DGRAM), rapid = ports.take(SOCK_STREAM);
  ASSERT_TRUE(video && node && clock && rapid);
  const auto dir = test::freshTempDir("run_network_" + codec + "_" + transport);
  auto keys = networkKeys(video, node, clock, codec);
  keys.push_back("network.transport=\"" + transport + "\"");
  std::string node_args =
      "robot-node --seconds 30 --camera virtual --set robot.rapid_port=" + std::to_string(rapid) +
      " --set run.virtual_camera_fps_hz=30";
  for (const auto& k : keys) node_args += " --set '" + k + "'";
  ports.release();  // the node binds them now
  test::BackgroundCommand node_process(test::periscopeCommand(node_args));

  // A still head at the mapping's origin: the arm is never engaged, yet it reports its held
  // pose, so the displayed view is the frame reprojected by the head's turn since capture; a
  // moving head would turn the frame codes out of view (the synthetic head's fast turns do,
  // as soon as a loaded machine delays the first frames).
  const auto still_head = dir / "still_head.txt";
  std::ofstream(still_head) << "0 0 0 0 1 0 0 0\n1 0 0 0 1 0 0 0\n";
  std::vector<std::string> o = {"display.mode=headless",
                                "pose.source=\"log\"",
                                "pose.log_file=\"" + still_head.string() + "\"",
                                "display.window_width_px=640",
                                "display.window_height_px=360",
                                "audio.enabled=false",
                                "telemetry.format=\"csv\"",
                                "telemetry.directory=\"" + dir.string() + "\"",
                                "run.seconds=5",
                                "camera.source=\"network\"",
                                "robot.mode=\"rapid\"",
                                "robot.address=\"127.0.0.1\"",
                                "robot.rapid_port=" + std::to_string(rapid)};
  o.insert(o.end(), keys.begin(), keys.end());
  ASSERT_TRUE(node_process.waitForOutput(kNodeReady)) << node_process.output();
  auto loaded = loadAppConfig(std::nullopt, o);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  RunHooks hooks;
  hooks.readback_every = 3;
  int decoded = 0, mismatches = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      // Sent in the node's clock, shown in this one's: on loopback the offset is ~0 but not
      // exactly, so the match is within the clock's error (<= 1 ms) rather than exact.
      if (std::llabs(found.code.capture_ns - rec.capture_ns) > core::kNsPerMs) ++mismatches;
    }
  };
  auto summary = runPeriscope(loaded->config, hooks);
  node_process.stop();  // the headset has what it needs; --seconds only bounds a stuck run
  const test::CliRun node_run = node_process.wait();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(node_run.exit_code, 0) << node_run.out;
  EXPECT_GT(summary->camera_frames_shown, 10u) << summary->camera_status << "\n" << node_run.out;
  EXPECT_GT(decoded, 0) << "no frame code in any displayed image; " << summary->camera_status;
  EXPECT_EQ(mismatches, 0) << "the display showed a different capture than telemetry says";
  EXPECT_NE(summary->robot_status.find("connected"), std::string::npos) << summary->robot_status;
  // The link reports the arm's pose (in each ack); never engaged, only the few acks of holds
  // bring one, so reprojection over RAPID is ReprojectionOverRapidUsesThePoseInEachAck's to
  // check. Here: the run does not say the link has none.
  EXPECT_EQ(summary->view_status.find("the robot link reports no arm pose"), std::string::npos)
      << summary->view_status;
  EXPECT_EQ(summary->robot_status.find("acks without pose"), std::string::npos)
      << summary->robot_status;
  // network.csv: the clock was followed and its offset is within 1 ms of the true zero.
  std::ifstream csv(dir / "network.csv");
  ASSERT_TRUE(csv) << "no network.csv";
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("time_ns,clock_synced_flag,clock_offset_ns", 0), 0u) << line;
  int synced_rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string t, synced, offset;
    std::getline(ss, t, ',');
    std::getline(ss, synced, ',');
    std::getline(ss, offset, ',');
    if (synced != "1") continue;
    ++synced_rows;
    EXPECT_LE(std::llabs(std::stoll(offset)), core::kNsPerMs) << line;
  }
  EXPECT_GT(synced_rows, 10);
  if (transport != "srt") return;
  EXPECT_NE(summary->camera_status.find("SRT"), std::string::npos) << summary->camera_status;
  // The passphrase: in no output of either side, no log line, no file of the run folder, and
  // not in `periscope config` (the effective configuration) with it in the environment.
  EXPECT_EQ(node_run.out.find(passphrase), std::string::npos) << "the node printed it";
  EXPECT_FALSE(own_log.str().empty()) << "the headset's log was not captured";
  EXPECT_EQ(own_log.str().find(passphrase), std::string::npos) << "the headset logged it";
  EXPECT_EQ(summary->camera_status.find(passphrase), std::string::npos);
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    ++files;
    std::ifstream f(e.path(), std::ios::binary);
    const std::string content((std::istreambuf_iterator<char>(f)), {});
    EXPECT_EQ(content.find(passphrase), std::string::npos) << e.path() << " holds it";
  }
  EXPECT_GT(files, 2);
  std::string config_args = "config --set 'network.srt_passphrase=\"" + passphrase + "\"'";
  for (const auto& k : keys) config_args += " --set '" + k + "'";
  const auto config = test::runPeriscope(config_args);
  EXPECT_EQ(config.exit_code, 0) << config.out;
  EXPECT_NE(config.out.find("srt_passphrase"), std::string::npos) << config.out;
  EXPECT_EQ(config.out.find(passphrase), std::string::npos) << config.out;
}

TEST(RunNetwork, SimulatedCellOverTheNetworkJpeg) {
  expectSimulatedCellOverTheNetwork("jpeg");
}

TEST(RunNetwork, SimulatedCellOverTheNetworkH264) {
  expectSimulatedCellOverTheNetwork("h264");
}

TEST(RunNetwork, SimulatedCellOverSrtKeepsThePassphraseSecret) {
  expectSimulatedCellOverTheNetwork("h264", "srt");
}

// Only the simulated cell's camera knows each frame's pose: with any other the pose log is a
// usage error, named, before anything is opened.
TEST(RunNetwork, CameraPoseLogNeedsTheVirtualCamera) {
  const auto out = test::tempFile("refused_camera_pose.csv");
  const auto node = test::runPeriscope(
      "robot-node --camera synthetic --seconds 1 --camera-pose-log '" + out.string() + "'");
  EXPECT_EQ(node.exit_code, 2) << node.out;
  EXPECT_NE(node.out.find("--camera-pose-log needs --camera virtual"), std::string::npos)
      << node.out;
  EXPECT_EQ(node.out.find("clock served"), std::string::npos) << node.out;
  EXPECT_FALSE(std::filesystem::exists(out));
}

double angleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return core::radToDeg(a.angularDistance(b));
}

// A run of `periscope run --camera network` against robot-node with reprojection on, engaged
// from the first frame: its telemetry folder, the node's camera pose log and the summary.
struct ArmPoseRun {
  std::filesystem::path dir, truth_csv;
  RunSummary summary;
  test::CliRun node;
};

// `protocol` "egm" or "rapid": how the headset talks to the node's virtual controller, and so
// where the arm's pose comes from (EGM feedback, or the pose in each RAPID ack).
void runEngagedWithReprojection(const std::string& protocol, int run_seconds, ArmPoseRun& out) {
  test::LoopbackPortSet ports;
  const int video = ports.take(SOCK_DGRAM, true), node = ports.take(SOCK_DGRAM, true),
            clock = ports.take(SOCK_DGRAM),
            robot = ports.take(protocol == "egm" ? SOCK_DGRAM : SOCK_STREAM);
  ASSERT_TRUE(video && node && clock && robot);
  out.dir = test::freshTempDir("run_network_reprojection_" + protocol);
  auto keys = networkKeys(video, node, clock, "jpeg");
  if (protocol == "egm")
    keys.insert(keys.end(),
                {"robot.sim.protocol=\"egm\"", "robot.egm_port=" + std::to_string(robot)});
  else
    keys.push_back("robot.rapid_port=" + std::to_string(robot));
  out.truth_csv = out.dir / "node_camera_pose.csv";
  std::string node_args = "robot-node --seconds " + std::to_string(run_seconds + 30) +
                          " --camera virtual --set run.virtual_camera_fps_hz=30 "
                          "--camera-pose-log '" +
                          out.truth_csv.string() + "'";
  for (const auto& k : keys) node_args += " --set '" + k + "'";
  ports.release();  // the node binds them now
  test::BackgroundCommand node_process(test::periscopeCommand(node_args));
  std::vector<std::string> o = {"display.mode=headless",
                                "display.window_width_px=640",
                                "display.window_height_px=360",
                                "audio.enabled=false",
                                "telemetry.format=\"csv\"",
                                "telemetry.directory=\"" + out.dir.string() + "\"",
                                "run.seconds=" + std::to_string(run_seconds),
                                "run.reprojection=true",
                                "run.prediction=true",
                                "camera.source=\"network\"",
                                "robot.mode=\"" + protocol + "\"",
                                "robot.address=\"127.0.0.1\""};
  o.insert(o.end(), keys.begin(), keys.end());
  ASSERT_TRUE(node_process.waitForOutput(kNodeReady)) << node_process.output();
  auto loaded = loadAppConfig(std::nullopt, o);
  RunHooks hooks;
  // As an operator with hold-to-run (a real link refuses engage_at_start): press the enable once
  // the picture is there, and press it anew (release, press) when a video stall has held and
  // disengaged the arm (a loaded machine can stall the stream past 250 ms) and the picture is
  // back. A press takes a few frames to show in the status: one press per 300 ms at most.
  int presses = 0;
  core::TimestampNs last_press_ns = 0;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& control) {
    const auto& st = control.robotStatus();
    const core::TimestampNs now_ns = core::Clock::nowNs();
    const bool picture = st.video_age_ms >= 0 && st.video_age_ms < 100;
    if (st.engaged || !picture || now_ns - last_press_ns < 300 * core::kNsPerMs) return;
    control.command(teleop::OperatorCommand::kEnableRelease);
    control.command(teleop::OperatorCommand::kEnableHold);
    last_press_ns = now_ns;
    ++presses;
  };
  core::Result<RunSummary> summary = core::Error{"not run"};
  if (loaded) summary = runPeriscope(loaded->config, hooks);
  node_process.stop();
  out.node = node_process.wait();
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  out.summary = *summary;
  std::printf("enable presses: %d (1 + one per video-stall hold)\n", presses);
  EXPECT_EQ(out.node.exit_code, 0) << out.node.out;
  ASSERT_GT(out.summary.camera_frames_shown, 50u) << out.summary.camera_status << "\n"
                                                  << out.node.out;
}

// robot_target.csv's rows as (time_ns, hold_flag, hold_reason_code).
struct TargetRow {
  core::TimestampNs time_ns = 0;
  int hold = 0, reason = 0;
};
std::vector<TargetRow> readTargetRows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // time_ns,seq_index,x_mm,...,hold_flag,hold_reason_code
  std::vector<TargetRow> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != 11) continue;
    rows.push_back({std::stoll(cells[0]), std::stoi(cells[9]), std::stoi(cells[10])});
  }
  return rows;
}

// A copy of the run's head and arm logs from `from_ns` on (rows whose first column, time_ns, is
// earlier are left out), with frames.csv as it is: the tracking comparison of the engaged part.
// The arm holds until the first picture is shown (hold-to-run with no video yet), which a
// loaded machine can delay by a second while the head turns: that part is no delay of the arm.
std::filesystem::path engagedPart(const std::filesystem::path& dir, core::TimestampNs from_ns) {
  const auto out = dir / "engaged";
  std::filesystem::create_directories(out);
  for (const char* name : {"head_pose.csv", "robot_state.csv"}) {
    std::ifstream in(dir / name);
    std::ofstream o(out / name);
    std::string line;
    std::getline(in, line);
    o << line << "\n";
    while (std::getline(in, line))
      if (std::stoll(line.substr(0, line.find(','))) >= from_ns) o << line << "\n";
  }
  std::filesystem::copy_file(dir / "frames.csv", out / "frames.csv");
  return out;
}

// The view leads the arm, each frame's correction is from the arm pose at its capture, and
// that pose is the one the node rendered the frame from (within p50_max_deg / p95_max_deg).
void expectViewFromTheArmPoseAtCapture(const ArmPoseRun& r, double p50_max_deg,
                                       double p95_max_deg) {
  const RunSummary* summary = &r.summary;
  const auto& dir = r.dir;
  const auto& truth_csv = r.truth_csv;
  const auto& node_run = r.node;
  analysis::AnalyzeOptions a;
  a.R_base_hmd = Eigen::Quaterniond(teleop::R_base_hmd());
  core::TimestampNs engaged_ns = 0;
  for (const auto& row : readTargetRows(dir / "robot_target.csv"))
    if (row.hold == 0) {
      engaged_ns = row.time_ns;
      break;
    }
  ASSERT_GT(engaged_ns, 0) << "the arm never followed";
  const std::array<std::filesystem::path, 1> inputs{engagedPart(dir, engaged_ns)};
  auto results = analysis::analyzeInputs(inputs, a);
  ASSERT_TRUE(results.ok()) << results.error().message;
  const analysis::DelayEstimate *view = nullptr, *robot = nullptr;
  const auto yaw = static_cast<std::size_t>(analysis::Axis::kYaw);
  for (const auto& t : results->tracking) {
    if (t.title.rfind("head vs displayed view", 0) == 0) view = &t.delay[yaw];
    if (t.title.rfind("head vs robot", 0) == 0) robot = &t.delay[yaw];
  }
  ASSERT_TRUE(view && robot) << "no head vs view or head vs robot comparison";
  ASSERT_TRUE(view->reliable) << "head -> displayed view yaw: no reliable delay";
  ASSERT_TRUE(robot->reliable) << "head -> robot yaw: no reliable delay";
  // The arm's history as the headset kept it (robot_state.csv: the same feedback samples).
  auto arm = analysis::readTelemetryPoses(dir / "robot_state.csv");
  ASSERT_TRUE(arm.ok()) << arm.error().message;
  core::PoseHistory history(arm->poses.size() + 2);
  for (const auto& p : arm->poses) history.push(p);
  const auto f = analysis::readFramesCsv(dir / "frames.csv");
  ASSERT_TRUE(f.ok()) << f.error().message;
  const std::size_t rows = f->capture_ns.size();
  ASSERT_GT(rows, 0u);
  ASSERT_TRUE(f->camera_seq_index.size() == rows && f->hold.size() == rows &&
              f->robot_pose_ns.size() == rows && f->correction_deg.size() == rows)
      << "frames.csv lacks the camera, hold, pose-at-capture or correction column";
  // The view leads what the camera alone would show. That picture lags the head as the arm does
  // (the robot delay, which prediction shortens), plus each frame's way from capture to the
  // display; reprojection must take at least half of that way off. (Against the arm's delay
  // alone the margin is the pipeline's, which load and prediction both move.)
  std::vector<double> capture_to_swap_s;
  for (std::size_t i = 0; i < rows; ++i)
    if (f->camera_seq_index[i] >= 0 && f->capture_ns[i] > 0)
      capture_to_swap_s.push_back(core::nsToS(f->swap_ns[i] - f->capture_ns[i]));
  ASSERT_FALSE(capture_to_swap_s.empty());
  std::nth_element(capture_to_swap_s.begin(),
                   capture_to_swap_s.begin() + capture_to_swap_s.size() / 2,
                   capture_to_swap_s.end());
  const double video_s = capture_to_swap_s[capture_to_swap_s.size() / 2];
  std::printf("capture to display p50 %.3f s\n", video_s);
  EXPECT_LT(view->delay_s, robot->delay_s + 0.5 * video_s)
      << "view " << view->delay_s << " s, robot " << robot->delay_s << " s, capture to display "
      << video_s << " s";
  // The truth: the pose each frame was rendered from, as the node logged it, by capture time
  // (the headset's capture_ns is the node's within the shared clock's error, <= 1 ms; frames
  // are 33 ms apart).
  auto truth = analysis::readTelemetryPoses(truth_csv);
  ASSERT_TRUE(truth.ok()) << truth.error().message << "\n" << node_run.out;
  const auto rendered = [&](core::TimestampNs t) -> const core::Pose* {
    const auto& v = truth->poses;
    auto it =
        std::lower_bound(v.begin(), v.end(), t - core::kNsPerMs,
                         [](const core::Pose& p, core::TimestampNs x) { return p.time_ns < x; });
    return it != v.end() && it->time_ns <= t + core::kNsPerMs ? &*it : nullptr;
  };
  std::vector<double> error_deg, error_at_swap_deg;
  int shown = 0, posed = 0, corrected = 0, moving = 0, from_capture = 0, from_shown_time = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (f->camera_seq_index[i] < 0 || f->hold[i]) continue;
    ++shown;
    if (f->robot_pose_ns[i] == 0) continue;
    ++posed;
    const Eigen::Quaterniond& shown_view = f->view[i];
    const double correction = f->correction_deg[i];
    const auto at_capture = history.at(f->capture_ns[i], 200 * core::kNsPerMs);
    const auto at_swap = history.at(f->swap_ns[i], 200 * core::kNsPerMs);
    if (!at_capture || !at_swap) continue;
    if (correction > 0.5) ++corrected;
    if (const core::Pose* t = rendered(f->capture_ns[i])) {
      error_deg.push_back(angleDeg(t->orientation, at_capture->orientation));
      error_at_swap_deg.push_back(angleDeg(t->orientation, at_swap->orientation));
    }
    // Frames where the arm turned between capture and display tell the two poses apart.
    if (angleDeg(at_capture->orientation, at_swap->orientation) < 0.5) continue;
    ++moving;
    if (std::abs(angleDeg(shown_view, at_capture->orientation) - correction) < 0.1) ++from_capture;
    if (std::abs(angleDeg(shown_view, at_swap->orientation) - correction) < 0.1) ++from_shown_time;
  }
  EXPECT_LT(summary->frames_without_capture_pose, summary->reprojected_frames / 10)
      << summary->view_status;
  EXPECT_GT(posed, 0.9 * shown) << posed << " of " << shown
                                << " engaged frames had the camera pose at capture";
  EXPECT_GT(corrected, 20) << "reprojection never corrected the view (identity?)";
  ASSERT_GT(moving, 20) << "the arm hardly turned between capture and display";
  EXPECT_GT(from_capture, 0.95 * moving) << from_capture << " of " << moving;
  // The pose at display time fits some frames by chance (equally far from the view), not most.
  EXPECT_LT(from_shown_time, 0.5 * moving) << from_shown_time << " of " << moving;
  const auto err = analysis::makeDistribution("error", "deg", error_deg);
  const auto err_swap = analysis::makeDistribution("error", "deg", error_at_swap_deg);
  std::printf(
      "%d of %d engaged frames with the camera pose at capture; pose error p50 %.3f p95 "
      "%.3f deg (at display time %.3f / %.3f); view delay %.3f s, robot %.3f s\n",
      posed, shown, err.p50, err.p95, err_swap.p50, err_swap.p95, view->delay_s, robot->delay_s);
  // And that pose is the one the picture shows: the headset's arm history at the capture time
  // against the pose the node rendered the frame from (0.03 deg p50, 0.35 deg p95 measured;
  // the pose at display time was 0.6 / 9.8 deg off).
  ASSERT_GT(err.samples.size(), static_cast<std::size_t>(posed / 2))
      << "few shown frames found in the node's pose log";
  EXPECT_LT(err.p50, p50_max_deg) << "p95 " << err.p95 << " deg; at display time p50 "
                                  << err_swap.p50;
  EXPECT_LT(err.p95, p95_max_deg) << "p50 " << err.p50 << " deg; at display time p95 "
                                  << err_swap.p95;
}

// Over EGM the controller reports the arm's pose, so the headset knows where the camera was at
// each networked frame's capture (its capture time on the shared clock, the arm's feedback
// history at that time) and reprojects from it: the displayed view follows the head well ahead
// of the arm, and each frame's correction is the rotation from exactly that pose (frames.csv:
// correction_deg = angle(view, arm pose at capture)), not from the identity nor from the pose
// the arm had by the time the frame was shown; and that pose is the one the node rendered the
// frame from (robot-node --camera-pose-log).
TEST(RunNetwork, ReprojectionOverTheNetworkUsesTheArmPoseAtCapture) {
  ArmPoseRun run;
  ASSERT_NO_FATAL_FAILURE(runEngagedWithReprojection("egm", 10, run));
  expectViewFromTheArmPoseAtCapture(run, 0.25, 1.5);
}

// Over the RAPID socket each ack carries the controller's measured flange pose (stamped when
// the ack arrived), one per acknowledged command: enough for the same reprojection (0.025 deg
// p50, 0.37 deg p95 measured against the node's log; 0.67 / 6.0 deg at display time). One pose
// per round trip is sparser than EGM's 4 ms feedback, so the bounds are a little looser.
TEST(RunNetwork, ReprojectionOverRapidUsesThePoseInEachAck) {
  ArmPoseRun run;
  ASSERT_NO_FATAL_FAILURE(runEngagedWithReprojection("rapid", 7, run));
  EXPECT_EQ(run.summary.view_status.rfind("reprojection on", 0), 0u) << run.summary.view_status;
  EXPECT_EQ(run.summary.view_status.find("reports no arm pose"), std::string::npos)
      << run.summary.view_status;
  EXPECT_EQ(run.summary.robot_status.find("acks without pose"), std::string::npos)
      << run.summary.robot_status;
  expectViewFromTheArmPoseAtCapture(run, 0.3, 2.0);
}

// The operator goes blind: the robot node (camera and controller) is killed while the arm is
// engaged and following. The pose loop holds the arm (hold_flag 1, reason 9 "video stalled")
// within safety.hold_on_video_stall_ms (250) + 100 ms of the kill, and no target follows it:
// the arm is disengaged until the operator engages again (this run never does).
TEST(RunNetwork, KillingTheRobotNodeHoldsTheArmWithinTheVideoStallLimit) {
  test::LoopbackPortSet ports;
  const int video = ports.take(SOCK_DGRAM, true), node = ports.take(SOCK_DGRAM, true),
            clock = ports.take(SOCK_DGRAM), rapid = ports.take(SOCK_STREAM);
  ASSERT_TRUE(video && node && clock && rapid);
  const auto dir = test::freshTempDir("run_network_video_stall");
  auto keys = networkKeys(video, node, clock, "jpeg");
  keys.push_back("robot.rapid_port=" + std::to_string(rapid));
  // A light load (15 fps, a small display): the default 250 ms must hold only after the kill,
  // also on a busy machine.
  std::string node_args =
      "robot-node --seconds 90 --camera virtual --set run.virtual_camera_fps_hz=15";
  for (const auto& k : keys) node_args += " --set '" + k + "'";
  ports.release();  // the node binds them now
  test::BackgroundCommand node_process(test::periscopeCommand(node_args));
  std::vector<std::string> o = {"display.mode=headless",
                                "telemetry.format=\"csv\"",  // robot_target.csv is read
                                "display.window_width_px=320",
                                "display.window_height_px=180",
                                "audio.enabled=false",
                                "telemetry.directory=\"" + dir.string() + "\"",
                                "run.seconds=60",
                                "run.estop_socket=off",
                                "camera.source=\"network\"",
                                "robot.mode=\"rapid\"",
                                "robot.address=\"127.0.0.1\""};
  o.insert(o.end(), keys.begin(), keys.end());
  ASSERT_TRUE(node_process.waitForOutput(kNodeReady)) << node_process.output();
  auto loaded = loadAppConfig(std::nullopt, o);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->config.enable.hold_on_video_stall_ms, 250.0) << "the default";
  core::TimestampNs kill_ns = 0;
  bool enabled = false;
  RunHooks hooks;
  hooks.on_frame = [&](const teleop::FrameRecord&, RunControl& control) {
    const auto& st = control.robotStatus();
    // Hold the enable, and never let go after the kill. A stall before the kill (a starved
    // machine) is the operator's to undo: release and hold again, as a person would.
    if (!enabled || (kill_ns == 0 && !st.engaged && st.video_stalls > 0)) {
      control.command(teleop::OperatorCommand::kEnableRelease);
      control.command(teleop::OperatorCommand::kEnableHold);
    }
    enabled = true;
    if (kill_ns == 0 && st.engaged && st.targets_sent >= 200) {
      kill_ns = core::Clock::nowNs();
      node_process.signal(SIGKILL);
    }
    if (kill_ns != 0 && core::Clock::nowNs() > kill_ns + 2 * core::kNsPerS) control.quit();
  };
  auto summary = runPeriscope(loaded->config, hooks);
  node_process.wait();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_NE(kill_ns, 0) << "never engaged and following: " << summary->text();
  EXPECT_GE(summary->video_stalls, 1u) << summary->text();
  EXPECT_NE(summary->arm_status.find("disengaged by: video stalled"), std::string::npos)
      << summary->arm_status;

  const auto rows = readTargetRows(dir / "robot_target.csv");
  const auto after = std::find_if(rows.begin(), rows.end(),
                                  [&](const TargetRow& r) { return r.time_ns > kill_ns; });
  // Hold reason code 9: video stalled (a limiter hold, say at a joint limit, may come first).
  const auto held = std::find_if(after, rows.end(),
                                 [](const TargetRow& r) { return r.hold == 1 && r.reason == 9; });
  ASSERT_NE(held, rows.end()) << "no video-stall hold in robot_target.csv after the kill";
  EXPECT_LE(core::nsToMs(held->time_ns - kill_ns), 250.0 + 100.0);
  EXPECT_TRUE(std::none_of(held, rows.end(), [](const TargetRow& r) { return r.hold == 0; }))
      << "a target after the stall: the arm moved without a re-engage";
}

}  // namespace
}  // namespace periscope::app::run
