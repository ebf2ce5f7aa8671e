// tests/test_run.cpp — `periscope run` end to end, headless (EGL), in-process: the displayed
// image is read back and its frame code decoded; emergency stop; fault runs.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "app/src/app_config.h"
#include "app/src/run/render_loop.h"
#include "app/src/run/run_session.h"
#include "capture/frame_code.h"
#include "core/pose.h"
#include "robotlink/virtual_controller.h"
#include "teleop/head_tracker.h"
#include "teleop/view_solver.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

std::filesystem::path freshDir(const std::string& name) {
  return test::freshTempDir(name);
}

// Defaults, headless and small (llvmpipe on 2 cores), plus the test's own overrides.
AppConfig configFor(const std::filesystem::path& dir, std::vector<std::string> extra) {
  std::vector<std::string> o = {
      "display.mode=headless",
      "display.window_width_px=960",
      "display.window_height_px=540",
      "audio.enabled=false",
      "telemetry.format=\"csv\"",
      "telemetry.directory=\"" + dir.string() + "\"",
      "run.seconds=4",
      // Not these tests' subject (test_run_network.cpp and test_teleop.cpp hold on a stall):
      // under ThreadSanitizer a 960x540 frame can take over 250 ms, and the stall hold would
      // disengage the arm these tests engage.
      "safety.hold_on_video_stall_ms=2000",
  };
  o.insert(o.end(), extra.begin(), extra.end());
  auto loaded = loadAppConfig(std::nullopt, o);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? loaded->config : AppConfig{};
}

std::vector<std::vector<double>> readCsvNumbers(const std::filesystem::path& file,
                                                std::vector<std::string>* header) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::vector<double>> rows;
  bool first = true;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    std::vector<std::string> names;
    while (std::getline(ss, cell, ',')) {
      if (first) {
        names.push_back(cell);
      } else {
        row.push_back(std::stod(cell));
      }
    }
    if (first) {
      if (header) *header = names;
      first = false;
    } else {
      rows.push_back(row);
    }
  }
  return rows;
}

int column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(Run, ReprojectionRotationIsIdentityWhenTheCameraIsWhereTheHeadWants) {
  const Eigen::Quaterniond q = core::fromEulerZyx(core::EulerZyxDeg{5, -10, 30});
  EXPECT_LT((teleop::reprojectionRotation(q, q) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // The head has turned 10 deg left (about base z) since capture: the desired view's forward
  // ray must land 10 deg to the left in the captured camera image (negative x, optical frame).
  // A camera looking along base +x: tool -z = base +x, tool y = base z, tool x = base -y.
  Eigen::Matrix3d R_base_tool;
  R_base_tool.col(0) = Eigen::Vector3d(0, -1, 0);
  R_base_tool.col(1) = Eigen::Vector3d(0, 0, 1);
  R_base_tool.col(2) = Eigen::Vector3d(-1, 0, 0);
  const Eigen::Quaterniond cap(R_base_tool);
  const Eigen::Quaterniond des =
      Eigen::Quaterniond(Eigen::AngleAxisd(core::degToRad(10), Eigen::Vector3d::UnitZ())) * cap;
  const Eigen::Vector3d forward_in_captured =
      teleop::reprojectionRotation(des, cap) * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(forward_in_captured.x(), forward_in_captured.z()), core::degToRad(-10),
              1e-9);
}

// The whole loop with every default (sim robot over the RAPID socket, virtual camera, synthetic
// head, reprojection and prediction on), verified by reading the display back: the frame code
// decoded from the displayed pixels names the capture the telemetry says was shown.
TEST(Run, DisplayedImageShowsTheCaptureTheTelemetryNames) {
  const auto dir = freshDir("e2e");
  AppConfig cfg =
      configFor(dir, {"run.engage_at_start=true", "pose.synthetic_fast_segments=false"});
  RunHooks hooks;
  hooks.readback_every = 3;
  int decoded = 0, readbacks = 0, mismatches = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const teleop::FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    ++readbacks;
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      if (found.code.capture_ns != rec.capture_ns) ++mismatches;
      EXPECT_EQ(found.code.frame_number, static_cast<std::uint32_t>(rec.camera_seq_index));
    }
    if (readbacks == 3) {
      cv::Mat m(img.height_px, img.width_px, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
      cv::Mat bgr;
      cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
      cv::imwrite((dir / "displayed.png").string(), bgr);
    }
  };
  auto summary = runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(summary->frames, 10u);
  EXPECT_GT(summary->camera_frames_shown, 3u);
  EXPECT_GT(summary->targets_sent, 10u) << "the engaged arm was sent targets";
  EXPECT_GT(readbacks, 2);
  EXPECT_GT(decoded, 0) << "no frame code found in any displayed image (see " << dir << ")";
  EXPECT_EQ(mismatches, 0) << "the display showed a different capture than telemetry says";

  // Telemetry of the run is complete and consistent.
  std::vector<std::string> h;
  auto frames = readCsvNumbers(dir / "frames.csv", &h);
  EXPECT_EQ(frames.size(), summary->frames);
  const int swap = column(h, "swap_ns"), pose = column(h, "pose_sample_ns"),
            cap = column(h, "capture_ns");
  for (const auto& r : frames) {
    if (r[static_cast<std::size_t>(cap)] == 0) continue;
    EXPECT_GT(r[static_cast<std::size_t>(swap)], r[static_cast<std::size_t>(cap)]);
    EXPECT_GT(r[static_cast<std::size_t>(swap)], r[static_cast<std::size_t>(pose)]);
  }
  for (const char* f : {"head_pose.csv", "robot_target.csv", "robot_state.csv", "commands.csv",
                        "capture.csv", "telemetry_summary.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  EXPECT_NE(summary->text().find("motion-to-photon"), std::string::npos);
}

// The stop is taken by the robot loop at its next tick, so it shows in the next frame or two on an
// idle machine; the bounds below hold on a loaded one. No target may follow it, ever.
TEST(Run, EmergencyStopHoldsTheArmWithinAFewFrames) {
  const auto dir = freshDir("estop");
  AppConfig cfg = configFor(dir, {"run.engage_at_start=true", "run.seconds=5"});
  RunHooks hooks;
  core::TimestampNs stop_cmd_ns = 0, stop_seen_ns = 0;
  std::uint64_t targets_at_stop = 0, targets_after = 0;
  std::int64_t stop_frame = -1;
  hooks.on_frame = [&](const teleop::FrameRecord& rec, RunControl& c) {
    const auto& st = c.robotStatus();
    if (stop_frame < 0 && st.targets_sent > 50) {
      c.command(teleop::OperatorCommand::kEmergencyStop);
      stop_cmd_ns = core::Clock::nowNs();
      stop_frame = rec.display_index;
    } else if (stop_frame >= 0 && st.emergency_stop && stop_seen_ns == 0) {
      stop_seen_ns = st.estop_ns;
      targets_at_stop = st.targets_sent;
      EXPECT_LE(rec.display_index, stop_frame + 10)
          << "the stop showed up more than 10 frames late";
      c.command(teleop::OperatorCommand::kEngage);  // refused while latched
    } else if (stop_seen_ns != 0) {
      targets_after = st.targets_sent;
      EXPECT_FALSE(st.engaged) << "engage must be refused while the stop is latched";
    }
  };
  auto summary = runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_GE(stop_frame, 0) << "the arm never got going";
  ASSERT_NE(stop_seen_ns, 0);
  EXPECT_LT(stop_seen_ns - stop_cmd_ns, 250 * core::kNsPerMs) << "stop took longer than 250 ms";
  EXPECT_EQ(targets_after, targets_at_stop) << "targets were sent after the emergency stop";

  // The measured arm stops: after the stop (plus a RAPID round trip, slow under load) it no
  // longer moves.
  std::vector<std::string> h;
  auto state = readCsvNumbers(dir / "robot_state.csv", &h);
  const int t = column(h, "time_ns"), x = column(h, "x_mm"), y = column(h, "y_mm"),
            z = column(h, "z_mm");
  std::optional<Eigen::Vector3d> at_rest;
  int after = 0;
  for (const auto& r : state) {
    if (r[static_cast<std::size_t>(t)] < double(stop_seen_ns + 200 * core::kNsPerMs)) continue;
    const Eigen::Vector3d p(r[static_cast<std::size_t>(x)], r[static_cast<std::size_t>(y)],
                            r[static_cast<std::size_t>(z)]);
    if (!at_rest) at_rest = p;
    EXPECT_LT((p - *at_rest).norm(), 0.5) << "the arm moved after the emergency stop";
    ++after;
  }
  EXPECT_GT(after, 10);
}

// The camera source ends (a 12-frame file, no loop): the display keeps refreshing.
TEST(Run, DisplayKeepsRefreshingWhenTheCameraEnds) {
  const auto dir = freshDir("camera_ends");
  const auto video = dir / "short.avi";
  {
    cv::VideoWriter w(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 60,
                      cv::Size(1280, 480));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 12; ++i) w.write(cv::Mat(480, 1280, CV_8UC3, cv::Scalar(20 * i, 100, 50)));
  }
  AppConfig cfg =
      configFor(dir, {"camera.source=file", "camera.file.path=\"" + video.string() + "\"",
                      "camera.file.loop=false", "run.seconds=3"});
  auto summary = runPeriscope(cfg);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_LE(summary->camera_frames_shown, 12u);
  EXPECT_GT(summary->frames, summary->camera_frames_shown + 5) << "display stopped with the camera";
  EXPECT_NE(summary->camera_status.find("ended"), std::string::npos) << summary->camera_status;
}

// The head pose source stalls (a 0.3 s log that does not loop): the limiter holds the arm.
TEST(Run, StalledPoseSourceHoldsTheArm) {
  const auto dir = freshDir("pose_stall");
  const auto log = dir / "head.txt";
  {
    std::ofstream f(log);
    for (int i = 0; i <= 30; ++i) f << (i * 0.01) << " 0 0 0 1 0 0 0\n";  // thesis format
  }
  AppConfig cfg = configFor(dir, {"run.engage_at_start=true", "pose.source=log",
                                  "pose.log_file=\"" + log.string() + "\"", "run.seconds=2.5"});
  teleop::RobotLoopStatus last;
  std::int64_t frames_after_stall = 0;
  auto summary = runPeriscope(
      cfg, RunHooks{[&](const teleop::FrameRecord&, RunControl& c) {
                      last = c.robotStatus();
                      if (last.hold && last.hold_reason == robotlink::HoldReason::kStaleInput)
                        ++frames_after_stall;
                    },
                    0, nullptr});
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_TRUE(last.hold);
  EXPECT_EQ(last.hold_reason, robotlink::HoldReason::kStaleInput);
  EXPECT_GT(frames_after_stall, 3) << "the display kept refreshing while the arm held";
}

// A real-controller run (robot.mode = rapid) against a virtual controller that is killed and
// restarted on the same port mid-run. The simulated cell films from the arm's reported pose, so
// the picture stops with the controller: the video-stall hold disengages the arm. The client
// reconnects, the refreshed hold's acks bring the pose back and with it the picture, and targets
// flow again only once the operator presses the enable anew.
TEST(Run, ControllerKilledAndRestartedIsReconnected) {
  const auto dir = freshDir("controller_restart");
  robotlink::VirtualControllerOptions vo;
  vo.rapid_port = 0;
  auto controller = robotlink::VirtualController::start(vo);
  ASSERT_TRUE(controller.ok()) << controller.error().message;
  const int port = (*controller)->rapidPort();
  AppConfig cfg = configFor(
      dir, {"robot.mode=rapid", "robot.rapid_port=" + std::to_string(port), "run.seconds=4",
            "safety.hold_on_video_stall_ms=250"});  // the default: the stall is part of this
  std::uint64_t sent_before_kill = 0, sent_at_restart = 0, sent_at_reengage = 0, sent_end = 0;
  core::TimestampNs killed_ns = 0;
  std::optional<std::unique_ptr<robotlink::VirtualController>> holder(std::move(*controller));
  int phase = 0;
  auto summary =
      runPeriscope(cfg, RunHooks{[&](const teleop::FrameRecord&, RunControl& c) {
                                   const auto& st = c.robotStatus();
                                   // Hold-to-run (a real link's default): hold the enable.
                                   if (phase == 0 && st.targets_sent == 0)
                                     c.command(teleop::OperatorCommand::kEnableHold);
                                   if (phase == 0 && st.targets_sent > 30) {
                                     sent_before_kill = st.targets_sent;
                                     holder.reset();  // the controller dies
                                     killed_ns = core::Clock::nowNs();
                                     phase = 1;
                                   } else if (phase == 1 && core::Clock::nowNs() - killed_ns >
                                                                500 * core::kNsPerMs) {
                                     robotlink::VirtualControllerOptions again;
                                     again.rapid_port = port;
                                     auto restarted = robotlink::VirtualController::start(again);
                                     ASSERT_TRUE(restarted.ok()) << restarted.error().message;
                                     holder = std::move(*restarted);
                                     sent_at_restart = st.targets_sent;
                                     phase = 2;
                                   } else if (phase == 2 && !st.engaged && st.video_age_ms >= 0 &&
                                              st.video_age_ms < 100) {
                                     // The stall held and disengaged the arm; the picture is
                                     // back (held, the arm still reports its pose): the
                                     // operator lets go of the enable and presses it again.
                                     sent_at_reengage = st.targets_sent;
                                     c.command(teleop::OperatorCommand::kEnableRelease);
                                     c.command(teleop::OperatorCommand::kEnableHold);
                                     phase = 3;
                                   } else if (phase == 3) {
                                     sent_end = st.targets_sent;
                                   }
                                 },
                                 0, nullptr});
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_EQ(phase, 3) << "the picture did not come back after the restart";
  // No motion between the stall's hold and the operator's new press; motion after it.
  EXPECT_EQ(sent_at_reengage, sent_at_restart) << "targets went out before the re-engage";
  EXPECT_GT(sent_end, sent_at_reengage) << "no targets after the operator re-engaged";
  EXPECT_NE(summary->robot_status.find("connected"), std::string::npos) << summary->robot_status;
  EXPECT_EQ(summary->robot_status.find("reconnects 0"), std::string::npos) << summary->robot_status;
  // Each ack carries the arm's pose, so the virtual camera renders from it, before and after
  // the restart.
  EXPECT_EQ(summary->camera_status.find("no robot feedback"), std::string::npos)
      << summary->camera_status;
  EXPECT_NE(summary->camera_status.find("running"), std::string::npos) << summary->camera_status;
}

TEST(Run, MissingAudioDeviceDoesNotStopTheRun) {
  const auto dir = freshDir("audio_missing");
  AppConfig cfg = configFor(
      dir, {"audio.enabled=true", "audio.input_device=\"no-such-microphone\"", "run.seconds=2"});
  auto summary = runPeriscope(cfg);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(summary->frames, 5u);
  EXPECT_NE(summary->audio_status.find("no sound"), std::string::npos) << summary->audio_status;
}

// Refused when the configuration loads, and again by runPeriscope for a hand-built one, before
// any telemetry is written.
TEST(Run, EngageAtStartIsRefusedForARealRobot) {
  const auto dir = freshDir("engage_real");
  auto loaded = loadAppConfig(std::nullopt, {"run.engage_at_start=true", "robot.mode=egm"});
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.error().message.find("run.engage_at_start"), std::string::npos)
      << loaded.error().message;
  AppConfig cfg = configFor(dir, {});
  cfg.run.engage_at_start = true;
  cfg.robot.mode = robotlink::RobotMode::kEgm;
  auto summary = runPeriscope(cfg);
  ASSERT_FALSE(summary.ok());
  EXPECT_NE(summary.error().message.find("run.engage_at_start"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "the run wrote telemetry";
}

}  // namespace
}  // namespace periscope::app::run

namespace periscope::app::run {
namespace {

// The embedded virtual controller over EGM: targets flow, the arm's feedback arrives at 250 Hz
// and feeds the virtual camera, so frames are shown with reprojection.
TEST(Run, SimulatedCellOverEgm) {
  const auto dir = freshDir("egm");
  AppConfig cfg =
      configFor(dir, {"run.engage_at_start=true", "robot.sim.protocol=egm", "run.seconds=3"});
  auto summary = runPeriscope(cfg);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(summary->targets_sent, 10u);
  EXPECT_GT(summary->camera_frames_shown, 3u) << summary->camera_status;
  EXPECT_NE(summary->robot_status.find("egm"), std::string::npos) << summary->robot_status;
  std::vector<std::string> h;
  auto state = readCsvNumbers(dir / "robot_state.csv", &h);
  EXPECT_GT(state.size(), 100u) << "EGM feedback at 250 Hz for 3 s";
}

// The pose loop and the display share the run's one head tracker: one predictor per run.
TEST(Run, OnePredictorServesThePoseLoopAndTheDisplay) {
  const auto dir = freshDir("one_predictor");
  // Until the arm has followed for a while (a slow first frame, as under ThreadSanitizer, holds
  // it until the picture is up); run.seconds only bounds it.
  AppConfig cfg = configFor(dir, {"run.engage_at_start=true", "run.seconds=30"});
  const std::uint64_t before = teleop::HeadTracker::predictorsMade();
  RunHooks hooks;
  hooks.on_frame = [](const teleop::FrameRecord&, RunControl& c) {
    if (c.robotStatus().targets_sent > 20) c.quit();
  };
  auto summary = runPeriscope(cfg, hooks);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_GT(summary->targets_sent, 10u);
  EXPECT_EQ(teleop::HeadTracker::predictorsMade() - before, 1u);
}

}  // namespace
}  // namespace periscope::app::run
