// tests/test_camera_registry.cpp — app/src/camera_registry.h: one call opens every camera
// camera.source names, for run, robot-node, record and calibrate alike, and where a source does
// not fit a command, or a value is bad, it says why before anything starts.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "app/src/app_config.h"
#include "app/src/camera_registry.h"
#include "camera_pose_test_support.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "loopback_ports.h"
#include "test_support.h"

namespace periscope::app {
namespace {

namespace fs = std::filesystem;

constexpr std::array<CameraUse, 4> kEveryUse{CameraUse::kRun, CameraUse::kRobotNode,
                                             CameraUse::kRecord, CameraUse::kCalibrate};

AppConfig configWith(const std::vector<std::string>& overrides) {
  auto loaded = loadAppConfig(std::nullopt, overrides);
  EXPECT_TRUE(loaded.ok()) << loaded.error().message;
  return loaded.ok() ? loaded->config : AppConfig{};
}

CameraRequest requestFor(CameraUse use, const core::PoseHistory* poses = nullptr) {
  CameraRequest r;
  r.use = use;
  r.camera_poses = poses;
  return r;
}

std::string useName(CameraUse use) {
  return std::string(core::enumName(kCameraUseNames, use));
}

// Starts `source` and waits (generously: shared machine) for a first frame; stops it again.
bool firstFrame(core::StereoSource& source, core::StereoFrame& frame) {
  core::FrameMailbox box;  // outlives the source's thread: stopped below
  source.start(box);
  const bool got = test::waitUntil([&] { return box.takeNewest(frame); });
  source.stop();
  return got;
}

// A camera pose history that holds for a minute: the tool looking along base +x at the cell.
void fillCameraPoses(core::PoseHistory& history) {
  const Eigen::Isometry3d T = test::toolLookingAlongBaseX();
  const core::TimestampNs t0 = core::Clock::nowNs();
  history.push(core::Pose::fromTransform(T, t0));
  history.push(core::Pose::fromTransform(T, t0 + core::sToNs(60)));
}

const std::vector<std::string> kSmallSynthetic = {"camera.source=synthetic", "camera.width_px=320",
                                                  "camera.height_px=120",
                                                  "camera.synthetic.code_cell_px=4"};

// The small virtual camera: the CPU ray caster (no EGL needed) at a fifth of 640x480 per eye.
const std::vector<std::string> kSmallVirtual = {
    "camera.source=virtual", "run.virtual_camera_renderer=cpu", "run.virtual_camera_scale=0.2",
    "run.virtual_camera_fps_hz=30"};

TEST(CameraRegistry, KnowsEveryNameCameraSourceTakesInItsOrder) {
  EXPECT_EQ(cameraSourceNames(), core::enumSpellings(capture::kCameraSourceNames));
  EXPECT_EQ(cameraSourceNames(),
            (std::vector<std::string>{"virtual", "uvc", "pair", "file", "synthetic", "network"}));
  EXPECT_EQ(AppConfig{}.camera.source, capture::CameraSource::kVirtual)
      << "`periscope run` shows the simulated cell unless told otherwise";
}

TEST(CameraRegistry, AnUnknownNameListsTheKnownOnes) {
  AppConfig c = configWith(kSmallSynthetic);
  c.camera.source = static_cast<capture::CameraSource>(42);
  auto r = openCamera(c, requestFor(CameraUse::kRun));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("camera.source = 42"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("virtual, uvc, pair, file, synthetic, network"),
            std::string::npos)
      << r.error().message;
  // In a file or on the command line, the configuration refuses it with the same list.
  auto bad = loadAppConfig(std::nullopt, {"camera.source=webcam"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("camera.source = 'webcam': expected one of \"virtual\", "
                                     "\"uvc\", \"pair\", \"file\", \"synthetic\", \"network\""),
            std::string::npos)
      << bad.error().message;
}

TEST(CameraRegistry, TheSyntheticPatternOpensForEveryCommand) {
  for (const CameraUse use : kEveryUse) {
    auto cam = openCamera(configWith(kSmallSynthetic), requestFor(use));
    ASSERT_TRUE(cam.ok()) << useName(use) << ": " << cam.error().message;
    EXPECT_EQ(cam->source->name(), "synthetic");
    EXPECT_EQ(cam->model.has_value(), use == CameraUse::kRun) << useName(use);
    EXPECT_DOUBLE_EQ(cam->fps_hz, 60);
    EXPECT_FALSE(cam->hud_line);
    core::StereoFrame f;
    ASSERT_TRUE(firstFrame(*cam->source, f)) << useName(use);
    EXPECT_EQ(f.width_px, 320);
    EXPECT_EQ(f.height_px, 120);
  }
}

TEST(CameraRegistry, ARecordingOpensAndAMissingOneIsARuntimeState) {
  const fs::path dir = test::freshTempDir("registry_file");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / ("frame_" + std::to_string(i) + ".png")).string(),
                cv::Mat(40, 160, CV_8UC3, cv::Scalar::all(60 * i)));
  auto cam = openCamera(configWith({"camera.source=file", "camera.file.path=" + dir.string(),
                                    "camera.file.loop=false", "camera.file.pacing=consumer"}),
                        requestFor(CameraUse::kRecord));
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_NE(cam->source->name().find(dir.string()), std::string::npos) << cam->source->name();
  core::StereoFrame f;
  ASSERT_TRUE(firstFrame(*cam->source, f));
  EXPECT_EQ(f.width_px, 160);

  // A path that is not there opens (the source reports it once started) ...
  const std::string absent = (dir / "absent.mkv").string();
  auto missing = openCamera(
      configWith({"camera.source=file", "camera.file.path=" + absent, "camera.file.loop=false"}),
      requestFor(CameraUse::kCalibrate));
  ASSERT_TRUE(missing.ok()) << missing.error().message;
  core::FrameMailbox box;
  missing->source->start(box);
  ASSERT_TRUE(test::waitUntil(
      [&] { return missing->source->status().state == core::SourceState::kFailed; }));
  EXPECT_NE(missing->source->status().reason.find("does not exist"), std::string::npos)
      << missing->source->status().reason;
  missing->source->stop();
  // ... but no path at all is a configuration error naming the key.
  AppConfig no_path = configWith(kSmallSynthetic);
  no_path.camera.source = capture::CameraSource::kFile;
  auto none = openCamera(no_path, requestFor(CameraUse::kRun));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("camera.file.path"), std::string::npos)
      << none.error().message;
  fs::remove_all(dir);
}

TEST(CameraRegistry, UvcAndPairOpenAndReportAMissingDevice) {
  auto uvc = openCamera(configWith({"camera.source=uvc", "camera.uvc.device=/nonexistent/video9",
                                    "camera.retry_initial_ms=50", "camera.retry_max_ms=50"}),
                        requestFor(CameraUse::kRecord));
  ASSERT_TRUE(uvc.ok()) << uvc.error().message;
  EXPECT_NE(uvc->source->name().find("/nonexistent/video9"), std::string::npos);
  core::FrameMailbox box;
  uvc->source->start(box);
  ASSERT_TRUE(
      test::waitUntil([&] { return uvc->source->status().state == core::SourceState::kNoSignal; }));
  EXPECT_NE(uvc->source->status().reason.find("/nonexistent/video9"), std::string::npos)
      << uvc->source->status().reason;
  uvc->source->stop();

  auto pair = openCamera(configWith({"camera.source=pair"}), requestFor(CameraUse::kRun));
  ASSERT_TRUE(pair.ok()) << pair.error().message;
  EXPECT_NE(pair->source->name().find("/dev/video1"), std::string::npos) << pair->source->name();
  auto same =
      loadAppConfig(std::nullopt, {"camera.source=pair", "camera.pair.right_device=/dev/video0"});
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.error().message.find("camera.pair.right_device"), std::string::npos);
}

TEST(CameraRegistry, TheSimulatedCellOpensWhereAnArmDrivesIt) {
  core::PoseHistory poses(64);
  fillCameraPoses(poses);
  const AppConfig c = configWith(kSmallVirtual);
  for (const CameraUse use : {CameraUse::kRun, CameraUse::kRobotNode}) {
    CameraRequest request = requestFor(use, &poses);
    std::atomic<int> frame_poses{0};
    request.on_frame_pose = [&](const core::Pose&) { ++frame_poses; };
    auto cam = openCamera(c, request);
    ASSERT_TRUE(cam.ok()) << useName(use) << ": " << cam.error().message;
    EXPECT_NE(cam->source->name().find("virtual"), std::string::npos) << cam->source->name();
    ASSERT_TRUE(cam->model.has_value()) << "the virtual camera renders with its model";
    EXPECT_EQ(cam->model->left.intrinsics.width_px, 128) << "640 px per eye, scaled by 0.2";
    EXPECT_DOUBLE_EQ(cam->fps_hz, 30) << "its own rate, not camera.fps_hz";
    core::StereoFrame f;
    ASSERT_TRUE(firstFrame(*cam->source, f)) << useName(use);
    EXPECT_EQ(f.width_px, 2 * 128);
    EXPECT_GE(frame_poses.load(), 1) << "each frame's pose is handed on";
  }
}

TEST(CameraRegistry, TheSimulatedCellIsRefusedWhereItMakesNoSense) {
  core::PoseHistory poses(64);
  fillCameraPoses(poses);
  const AppConfig c = configWith(kSmallVirtual);
  // No arm: nothing moves the camera.
  for (const CameraUse use : {CameraUse::kRecord, CameraUse::kRun}) {
    auto r = openCamera(c, requestFor(use));
    ASSERT_FALSE(r.ok()) << useName(use);
    EXPECT_NE(r.error().message.find("camera.source = \"virtual\""), std::string::npos);
    EXPECT_NE(r.error().message.find("`periscope " + useName(use) + "` drives no arm"),
              std::string::npos)
        << r.error().message;
  }
  // No chessboard in the cell, arm or not.
  auto r = openCamera(c, requestFor(CameraUse::kCalibrate, &poses));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no chessboard"), std::string::npos) << r.error().message;
}

// A node that is not there: the stream opens and waits for it, as `periscope run` always has;
// only the robot node itself refuses it.
TEST(CameraRegistry, TheNetworkStreamWaitsForANodeThatIsNotThere) {
  test::LoopbackPortSet ports;
  const int node_video = ports.take(SOCK_DGRAM, true), clock = ports.take(SOCK_DGRAM);
  ASSERT_TRUE(node_video && clock) << "no free loopback port";
  ports.release();
  const AppConfig c =
      configWith({"camera.source=network", "camera.width_px=640", "camera.height_px=240",
                  "network.headset_address=\"127.0.0.1\"", "network.node_address=\"127.0.0.1\"",
                  "network.video_port=0", "network.node_video_port=" + std::to_string(node_video),
                  "network.clock_port=" + std::to_string(clock), "network.audio_codec=\"off\""});
  for (const CameraUse use : {CameraUse::kRun, CameraUse::kRecord, CameraUse::kCalibrate}) {
    auto cam = openCamera(c, requestFor(use));
    ASSERT_TRUE(cam.ok()) << useName(use) << ": " << cam.error().message;
    EXPECT_NE(cam->source->name().find("network"), std::string::npos) << cam->source->name();
    ASSERT_TRUE(cam->hud_line);
    EXPECT_NE(cam->hud_line().find("clock not yet followed"), std::string::npos) << cam->hud_line();
    EXPECT_EQ(cam->model.has_value(), use == CameraUse::kRun);
    if (use == CameraUse::kRun) {
      EXPECT_EQ(cam->model->left.intrinsics.width_px, 320) << "scaled to the stream's eye width";
    }
    core::FrameMailbox box;
    cam->source->start(box);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const core::SourceStatus st = cam->source->status();
    EXPECT_EQ(st.state, core::SourceState::kConnecting) << st.reason;
    EXPECT_NE(st.reason.find("waiting for the node"), std::string::npos) << st.reason;
    core::StereoFrame f;
    EXPECT_FALSE(box.takeNewest(f));
    cam->source->stop();
  }
  auto node = openCamera(c, requestFor(CameraUse::kRobotNode));
  ASSERT_FALSE(node.ok());
  EXPECT_NE(node.error().message.find("would stream the stream"), std::string::npos)
      << node.error().message;
  // A bad address is the network part's error, found before anything is bound.
  AppConfig bad = c;
  bad.network.node_address = "robot.local";
  auto r = openCamera(bad, requestFor(CameraUse::kRun));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("network.node_address"), std::string::npos) << r.error().message;
}

TEST(CameraRegistry, BadValuesAreRefusedBeforeAnythingOpens) {
  AppConfig odd = configWith(kSmallSynthetic);
  odd.camera.width_px = 321;
  auto r = openCamera(odd, requestFor(CameraUse::kRecord));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("camera.width_px"), std::string::npos) << r.error().message;
  // Out-of-range values in a file or an override are the configuration's to refuse.
  auto scale = loadAppConfig(std::nullopt, {"camera.source=virtual", "run.virtual_camera_scale=0"});
  ASSERT_FALSE(scale.ok());
  EXPECT_NE(scale.error().message.find("run.virtual_camera_scale = 0: out of range"),
            std::string::npos)
      << scale.error().message;
}

// The camera model is read where it is used: a run needs it, a recording does not, and
// calibrate may be writing the very file camera.calibration_file names.
TEST(CameraRegistry, TheCalibrationFileIsReadOnlyWhereTheModelIsUsed) {
  std::vector<std::string> o = kSmallSynthetic;
  o.push_back("camera.calibration_file=/nonexistent/calibration.yaml");
  const AppConfig c = configWith(o);
  auto run = openCamera(c, requestFor(CameraUse::kRun));
  ASSERT_FALSE(run.ok());
  EXPECT_NE(run.error().message.find("/nonexistent/calibration.yaml"), std::string::npos)
      << run.error().message;
  EXPECT_TRUE(openCamera(c, requestFor(CameraUse::kRecord)).ok());
  EXPECT_TRUE(openCamera(c, requestFor(CameraUse::kCalibrate)).ok());
  EXPECT_TRUE(openCamera(c, requestFor(CameraUse::kRobotNode)).ok());
}

}  // namespace
}  // namespace periscope::app
