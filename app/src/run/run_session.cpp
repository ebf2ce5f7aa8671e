// app/src/run/run_session.cpp — wires the parts for `periscope run` and owns their lifetimes.
#include "app/src/run/run_session.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <optional>

#include "app/src/camera_registry.h"
#include "app/src/run/input_wiring.h"
#include "app/src/run/render_loop.h"
#include "audio/audio_telemetry.h"
#include "audio/supervisor.h"
#include "core/capture_telemetry.h"
#include "core/frame_mailbox.h"
#include "core/run_folder.h"
#include "core/stop_signal.h"
#include "network/network_audio_source.h"
#include "network/network_telemetry.h"
#include "robotlink/robot_link.h"
#include "robotlink/robot_telemetry.h"
#include "robotlink/telemetry_records.h"
#include "teleop/feedback_loop.h"
#include "teleop/head_mapping.h"

namespace periscope::app::run {
namespace {

// Streams of one run; every pointer is null when telemetry is off.
struct RunStreams {
  std::optional<core::RunFolder> folder;
  std::unique_ptr<core::TelemetryWriter> writer;
  core::TelemetryStream* head_pose = nullptr;
  core::TelemetryStream* robot_target = nullptr;
  core::TelemetryStream* robot_state = nullptr;
  core::TelemetryStream* commands = nullptr;
  core::TelemetryStream* frames = nullptr;
  core::TelemetryStream* capture = nullptr;
  core::TelemetryStream* audio = nullptr;
  core::TelemetryStream* network = nullptr;  // only with camera.source = "network"
};

template <class T>
struct Tag {
  using type = T;
};

core::Result<RunStreams> openStreams(const core::TelemetryConfig& c, bool network_camera) {
  RunStreams s;
  if (!c.enabled) return s;
  auto folder = core::prepareRunFolder(c);
  if (!folder) return folder.error();
  if (!folder->warning.empty()) spdlog::warn("telemetry: {}", folder->warning);
  spdlog::info("telemetry: writing to {}", folder->describe());
  s.folder = std::move(*folder);
  auto w = core::TelemetryWriter::open(s.folder->directory, c.options());
  if (!w) return w.error();
  s.writer = std::move(*w);
  auto add = [&](auto tag, std::string_view name, core::TelemetryStream*& out) -> core::Status {
    using Record = typename decltype(tag)::type;
    auto r = s.writer->addStream<Record>(name);
    if (!r) return r.error();
    out = *r;
    return {};
  };
  for (auto st : {add(Tag<robotlink::HeadPoseRecord>{}, "head_pose", s.head_pose),
                  add(Tag<robotlink::RobotTargetRecord>{}, "robot_target", s.robot_target),
                  add(Tag<robotlink::RobotStateRecord>{}, "robot_state", s.robot_state),
                  add(Tag<robotlink::CommandRecord>{}, "commands", s.commands),
                  add(Tag<teleop::FrameRecord>{}, "frames", s.frames),
                  add(Tag<core::CaptureRecord>{}, "capture", s.capture),
                  add(Tag<audio::AudioStatusRecord>{}, "audio", s.audio)}) {
    if (!st) return st.error();
  }
  if (network_camera) {
    if (auto st = add(Tag<network::NetworkRecord>{}, "network", s.network); !st) return st.error();
  }
  return s;
}

// The audio passthrough's supervisor (null with audio off): the local microphone, or with
// audio.input = "network" the robot node's, each (re)open binding the audio ports and following
// the node's clock.
core::Result<std::unique_ptr<audio::AudioSupervisor>> startSound(const AppConfig& config,
                                                                 core::TelemetryStream* telemetry) {
  if (!config.audio.enabled) return std::unique_ptr<audio::AudioSupervisor>();
  if (config.audio.input != audio::AudioInput::kNetwork)
    return std::make_unique<audio::AudioSupervisor>(config.audio, telemetry);
  return std::make_unique<audio::AudioSupervisor>(
      config.audio,
      [net = config.network, rate_hz = config.audio.sample_rate_hz]()
          -> core::Result<std::unique_ptr<core::StreamInput>> {
        auto s = network::NetworkAudioSource::open(net, rate_hz);
        if (!s) return s.error();
        return std::unique_ptr<core::StreamInput>(std::move(*s));
      },
      telemetry);
}

// What the operator must know before the arm can move: limits unlocked past the IRB 140's,
// plain RTP off loopback (allowed by network.allow_plaintext).
void warnAtStart(const AppConfig& config) {
  for (const auto& limit : unlockedLimits(config))
    spdlog::warn("UNSAFE LIMITS (safety.allow_unsafe_limits = true): {}", limit);
  const bool network_in =
      config.camera.source == capture::CameraSource::kNetwork ||
      (config.audio.enabled && config.audio.input == audio::AudioInput::kNetwork);
  if (network_in)
    if (const auto plain = network::plaintextWarning(config.network); !plain.empty())
      spdlog::warn("{}", plain);
}

// The pose loop's parts as the config says; it reads the head from `source`.
teleop::RobotLoopParts robotLoopParts(const AppConfig& config,
                                      std::unique_ptr<tracking::PoseSource> source) {
  teleop::RobotLoopParts parts;
  parts.source = std::move(source);
  parts.safety = config.safety;
  parts.prediction_enabled = config.run.prediction;
  parts.horizon_ms = config.prediction.horizon_ms;
  parts.loop_rate_hz = config.run.pose_loop_hz;
  parts.enable = teleop::resolveEnableMode(config.enable.enable,
                                           config.robot.mode == robotlink::RobotMode::kSim);
  parts.hold_on_video_stall_ms = config.enable.hold_on_video_stall_ms;
  return parts;
}

// The HUD's telemetry line: empty while recording, the reason once it stopped.
std::function<std::string()> telemetryStatus(const core::TelemetryWriter* writer) {
  if (!writer) return nullptr;
  return [writer] { return writer->recordingFailure(); };
}

}  // namespace

core::Result<RunSummary> runPeriscope(const AppConfig& config, const RunHooks& hooks,
                                      std::optional<std::filesystem::path> tuning_file) {
  const RunConfig& rc = config.run;
  // loadAppConfig has validated already; a caller that built the AppConfig itself has not.
  if (auto st = validateAppConfig(config); !st) return st.error();
  warnAtStart(config);

  // The stop inputs come first and go last: a run that cannot have its control socket does not
  // start, and a stop during shutdown still holds the arm (StopRelay).
  StopRelay stops;
  auto estop_socket = startEstopSocket(rc, stops);
  if (!estop_socket) return estop_socket.error();

  const bool network_camera = config.camera.source == capture::CameraSource::kNetwork;
  auto streams = openStreams(config.telemetry, network_camera);
  if (!streams) return streams.error();
  if (streams->writer) streams->writer->writeRunConfig(effectiveConfigToml(config));

  // The camera camera.source names, opened before anything runs (started below), so one that
  // cannot be had ends the run here. Its model is that of the frames it delivers. The virtual
  // camera films the cell from camera_history, which the feedback loop fills.
  core::PoseHistory camera_history(4096);
  core::FrameMailbox mailbox;  // outlives the camera
  mailbox.setTelemetry(streams->capture);
  CameraRequest request;
  request.use = CameraUse::kRun;
  request.camera_poses = &camera_history;
  request.network_telemetry = streams->network;
  auto opened_camera = openCamera(config, request);
  if (!opened_camera) return opened_camera.error();
  const core::StereoCalibration calibration = std::move(*opened_camera->model);
  std::unique_ptr<core::StereoSource> camera = std::move(opened_camera->source);
  const std::function<std::string()> network_status = opened_camera->hud_line;

  // Robot side: link, feedback, then the pose loop (which may command at once).
  auto link = robotlink::openRobotLink(config.robot, streams->commands);
  if (!link) return link.error();
  stops.attachLink(**link);
  // Every return from here on: the socket's stops must not reach a link that is gone.
  struct DetachLink {
    StopRelay& stops;
    std::unique_ptr<teleop::EstopSocket>& socket;
    ~DetachLink() {
      socket.reset();
      stops.detachLink();
    }
  } detach_link{stops, *estop_socket};
  const Eigen::Isometry3d T_flange_camera = teleop::cameraToolFrame(config.mapping);
  // The run's one head tracker: the pose loop writes it, the render loop reads it.
  auto head = teleop::HeadTracker::create(config.prediction, config.mapping);
  if (!head) return head.error();
  teleop::FeedbackLoop feedback(**link, T_flange_camera, camera_history, streams->robot_state);
  if (rc.reprojection && !(*link)->hasFeedback())
    spdlog::warn(
        "reprojection: the robot link reports no arm pose, so no frame has a camera pose at "
        "capture to reproject from and each is shown as captured");

  // The OpenXR display attaches its head to this slot once its session exists.
  std::shared_ptr<tracking::HeadLocatorSlot> openxr_head;
  if (config.display.mode == renderer::DisplayMode::kOpenXr)
    openxr_head = std::make_shared<tracking::HeadLocatorSlot>();
  std::string pose_fallback;
  auto source = tracking::openPoseSource(config.pose, &pose_fallback, openxr_head);
  if (!source) return source.error();
  if (!pose_fallback.empty()) spdlog::warn("pose: {}", pose_fallback);
  teleop::RobotLoopParts parts = robotLoopParts(config, std::move(*source));
  const bool hold_to_run = parts.enable == teleop::EnableMode::kHoldToRun;
  auto robot_loop = teleop::RobotLoop::start(std::move(parts), **link, **head, streams->head_pose,
                                             streams->robot_target);
  if (!robot_loop) return robot_loop.error();
  stops.attachLoop(**robot_loop);
  // On an early return the loop must leave the relay before it is destroyed.
  struct RetireLoop {
    StopRelay& stops;
    std::unique_ptr<teleop::RobotLoop>& loop;
    ~RetireLoop() { stops.retireLoop(loop); }
  } retire_loop{stops, *robot_loop};
  // Only with the virtual controller (validate()); with hold-to-run it holds the enable for the
  // run, as a program would.
  if (rc.engage_at_start)
    (*robot_loop)
        ->command(hold_to_run ? teleop::OperatorCommand::kEnableHold
                              : teleop::OperatorCommand::kEngage);

  camera->start(mailbox);

  auto sound = startSound(config, streams->audio);
  if (!sound) return sound.error();

  RenderLoopParts rp{config,         calibration,
                     **link,         **robot_loop,
                     *camera,        mailbox,
                     **head,         camera_history,
                     sound->get(),   streams->frames,
                     tuning_file,    openxr_head,
                     network_status, telemetryStatus(streams->writer.get())};
  rp.stops = &stops;
  auto summary = runRenderLoop(rp, hooks);

  // What the camera last said, before it is stopped.
  const core::SourceStatus camera_status = camera->status();

  // Orderly shutdown: camera first (it reads the feedback), then the pose loop (it tells the
  // link to hold; stops from then on hold the link directly), then the control socket, then the
  // link; the telemetry writer flushes last.
  camera->stop();
  stops.retireLoop(*robot_loop);
  if (summary) {
    summary->robot_status = (*link)->statusLine();
    summary->camera_status =
        camera->name() + ": " + core::sourceStateName(camera_status.state) +
        (camera_status.reason.empty() ? "" : " (" + camera_status.reason + ")");
    summary->mailbox_dropped = mailbox.droppedCount();
    summary->output_status = streams->folder ? streams->folder->describe() : "telemetry off";
    if (streams->writer && !streams->writer->recordingFailure().empty()) {
      summary->output_status += " — " + streams->writer->recordingFailure();
    }
  }
  sound->reset();
  return summary;
}

}  // namespace periscope::app::run
