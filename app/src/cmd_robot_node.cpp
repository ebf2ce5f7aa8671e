// app/src/cmd_robot_node.cpp — `periscope robot-node`: the robot-side PC's half of remote
// operation.
//
// Captures the camera next to the robot and streams it to network.headset_address (RTP through
// rtpbin, network.video_codec), with the [audio] input (the microphone, network.audio_codec),
// serving its own clock for the headset to follow so capture times stay meaningful across
// machines. The camera is camera.source's (app/src/camera_registry.h); with camera.source =
// "virtual" the simulated cell's camera, driven by an embedded virtual controller that the
// headset's `periscope run --robot rapid|egm` commands (the two-machine setup in miniature;
// docs/network.md).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>

#include "app/src/camera_registry.h"
#include "app/src/cli_choice.h"
#include "app/src/commands.h"
#include "app/src/node_virtual_cell.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stop_signal.h"
#include "network/microphone_streamer.h"
#include "network/shared_clock.h"
#include "network/video_sender.h"
#include "robotlink/robotlink_config.h"
#include "teleop/head_mapping.h"

namespace periscope::app {
namespace {

int failed(const std::string& why) {
  spdlog::error("robot-node: {}", why);
  return kExitRuntimeFailure;
}

// --camera-pose-log: the pose each virtual camera frame was rendered from (the truth a headset's
// reprojection can be checked against). The capture thread adds; written after it stopped.
class CameraPoseLog {
 public:
  static constexpr std::size_t kMaxPoses = 1 << 18;  // over an hour at 60 fps
  // All of it up front: add() runs on the camera's capture thread and must not reallocate.
  explicit CameraPoseLog(std::filesystem::path file) : file_(std::move(file)) {
    poses_.reserve(kMaxPoses);
  }
  void add(const core::Pose& p) {
    if (poses_.size() < kMaxPoses) poses_.push_back(p);
  }
  // time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz (robot_state.csv's pose columns), one row per frame.
  core::Status write() const {
    std::ofstream out(file_);
    out << "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
    for (const auto& p : poses_)
      out << fmt::format("{},{:.3f},{:.3f},{:.3f},{:.9f},{:.9f},{:.9f},{:.9f}\n", p.time_ns,
                         p.position_mm.x(), p.position_mm.y(), p.position_mm.z(), p.orientation.w(),
                         p.orientation.x(), p.orientation.y(), p.orientation.z());
    out.flush();
    if (!out) return core::Error{"--camera-pose-log " + file_.string() + ": could not write it"};
    spdlog::info("robot-node: {} camera poses written to {}{}", poses_.size(), file_.string(),
                 poses_.size() == kMaxPoses ? " (full: later frames left out)" : "");
    return {};
  }

 private:
  std::filesystem::path file_;
  std::vector<core::Pose> poses_;
};

// The once-a-second status lines.
void reportOnce(const network::VideoSender& sender, const core::StereoSource& camera,
                const network::MicrophoneStreamer* microphone) {
  const auto s = sender.stats();
  const auto cs = camera.status();
  spdlog::info(
      "robot-node: {} frames sent, {} key frame requests, {} foreign RTCP dropped; camera {}{}",
      s.frames_sent, s.key_frame_requests, s.foreign_rtcp_dropped, core::sourceStateName(cs.state),
      cs.reason.empty() ? "" : " (" + cs.reason + ")");
  if (!microphone) return;
  const auto a = microphone->stats();
  spdlog::info("robot-node: audio {} frames sent, {}{}", a.frames_sent,
               a.capturing ? "capturing" : "no microphone",
               a.last_error.empty() ? "" : " (" + a.last_error + ")");
}

int runNode(const AppConfig& config, double seconds, const std::string& pose_log_file) {
  std::unique_ptr<CameraPoseLog> pose_log;
  if (!pose_log_file.empty()) {
    if (config.camera.source != capture::CameraSource::kVirtual) {
      spdlog::error(
          "robot-node: --camera-pose-log needs --camera virtual (only the simulated cell's "
          "camera knows the pose of each frame)");
      return kExitUsage;
    }
    pose_log = std::make_unique<CameraPoseLog>(pose_log_file);
  }
  const network::NetworkConfig& net = config.network;
  auto clock = network::NodeClockServer::start(net.node_address, net.clock_port);
  if (!clock) return failed(clock.error().message);
  spdlog::info("robot-node: clock served on {}:{}", net.node_address, (*clock)->port());

  // The cell before the camera: the virtual camera reads the cell's pose history, so the camera
  // must be destroyed first (locals go in reverse order).
  std::unique_ptr<NodeVirtualCell> cell;
  if (config.camera.source == capture::CameraSource::kVirtual) {
    const auto options = robotlink::virtualControllerOptions(config.robot);
    auto started = NodeVirtualCell::start(options, teleop::cameraToolFrame(config.mapping));
    if (!started) {
      spdlog::error("robot-node: virtual controller: {}", started.error().message);
      return kExitRuntimeFailure;
    }
    cell = std::move(*started);
    if (options.protocol == robotlink::VirtualControllerOptions::Protocol::kRapid)
      spdlog::info("robot-node: virtual controller, RAPID socket on {}:{}", options.bind_address,
                   cell->controller().rapidPort());
    else
      spdlog::info("robot-node: virtual controller, EGM to {}:{}", options.egm_sensor_address,
                   options.egm_sensor_port);
  }
  CameraRequest request;
  request.use = CameraUse::kRobotNode;
  if (cell) request.camera_poses = &cell->cameraHistory();
  if (pose_log)
    request.on_frame_pose = [log = pose_log.get()](const core::Pose& p) { log->add(p); };
  auto opened = openCamera(config, request);
  if (!opened) {
    spdlog::error("robot-node: {}", opened.error().message);
    return kExitUsage;
  }
  std::unique_ptr<core::StereoSource> camera = std::move(opened->source);
  const double fps_hz = opened->fps_hz;

  auto sender = network::VideoSender::open(net, fps_hz);
  if (!sender) return failed(sender.error().message);
  // The microphone streams on its own thread; a missing one is retried and never stops video.
  std::unique_ptr<network::MicrophoneStreamer> microphone;
  if (config.audio.enabled && net.audio_codec != network::AudioCodec::kOff) {
    // The packet size the video sender chose (the path asked once) holds for audio too.
    network::NetworkConfig audio_net = net;
    audio_net.mtu_bytes = (*sender)->mtuBytes();
    auto started = network::MicrophoneStreamer::start(config.audio, audio_net);
    if (!started) return failed(started.error().message);
    microphone = std::move(*started);
  }
  core::FrameMailbox mailbox;
  camera->start(mailbox);
  spdlog::info("robot-node: camera {}", camera->name());

  core::StereoFrame frame;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  core::TimestampNs next_report_ns = start_ns + core::kNsPerS;
  int exit_code = kExitOk;
  while (!core::stopRequested()) {
    const core::TimestampNs now = core::Clock::nowNs();
    if (seconds > 0 && now - start_ns >= core::sToNs(seconds)) break;
    if (mailbox.takeNewest(frame)) {
      if (auto st = (*sender)->send(frame); !st) {
        // A refused frame (geometry change) is skipped; a broken pipeline ends the node.
        const auto stats = (*sender)->stats();
        spdlog::warn("robot-node: {}", st.error().message);
        if (!stats.error.empty()) {
          exit_code = kExitRuntimeFailure;
          break;
        }
      }
    } else {
      core::Clock::sleepUntilNs(now + core::kNsPerMs);
    }
    if (now >= next_report_ns) {
      next_report_ns += core::kNsPerS;
      reportOnce(**sender, *camera, microphone.get());
    }
  }
  camera->stop();
  microphone.reset();
  const auto s = (*sender)->stats();
  spdlog::info("robot-node: stopping after {} frames sent", s.frames_sent);
  if (pose_log)
    if (auto st = pose_log->write(); !st) return failed(st.error().message);
  return exit_code;
}

}  // namespace

void addRobotNodeCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "robot-node",
      "Robot-side PC: stream the camera and microphone to network.headset_address (RTP), serve "
      "the shared clock");
  struct Flags {
    double seconds = 0;
    std::optional<capture::CameraSource> camera;  // --camera: camera.source
    std::optional<network::VideoCodec> codec;
    std::optional<network::AudioCodec> audio_codec;
    std::string camera_pose_log;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--seconds", f->seconds, "Stop after this many seconds (0: until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  addCameraOption(*cmd, f->camera,
                  "Camera: virtual (simulated cell with its embedded virtual controller), uvc, "
                  "pair, file, synthetic",
                  /*with_network=*/false);
  addChoiceOption(*cmd, "--codec", f->codec, network::kVideoCodecNames,
                  "Video codec: raw, jpeg, h264 (network.video_codec)");
  addChoiceOption(*cmd, "--audio-codec", f->audio_codec, network::kAudioCodecNames,
                  "Microphone codec: opus, l16, off (network.audio_codec)");
  cmd->add_option("--camera-pose-log", f->camera_pose_log,
                  "With --camera virtual: write each frame's camera pose (CSV, at its capture "
                  "time) to this file at exit, to check a headset's reprojection against");
  cmd->callback([&ctx, f] {
    auto& o = ctx.overrides;
    cameraOverrides(f->camera, o);
    if (f->codec)
      o.push_back(enumOverride("network.video_codec", network::kVideoCodecNames, *f->codec));
    if (f->audio_codec)
      o.push_back(enumOverride("network.audio_codec", network::kAudioCodecNames, *f->audio_codec));
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = runNode(loaded->config, f->seconds, f->camera_pose_log);
  });
}

}  // namespace periscope::app
