// app/src/run/run_session.cpp — wires the parts for `periscope run` and owns their lifetimes.
#include "app/src/run/run_session.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>

#include "app/src/run/feedback_loop.h"
#include "app/src/run/render_loop.h"
#include "app/src/run/run_folder.h"
#include "audio/audio_telemetry.h"
#include "audio/supervisor.h"
#include "capture/calibration_file.h"
#include "capture/capture_telemetry.h"
#include "capture/frame_mailbox.h"
#include "capture/open_source.h"
#include "core/stop_signal.h"
#include "network/network_audio_source.h"
#include "network/network_source.h"
#include "network/network_telemetry.h"
#include "robotlink/robot_link.h"
#include "robotlink/robot_telemetry.h"
#include "robotlink/telemetry_records.h"
#include "simcell/virtual_camera_source.h"
#include "tracking/head_mapping.h"

namespace periscope::app::run {
namespace {

// Streams of one run; every pointer is null when telemetry is off.
struct RunStreams {
  std::optional<RunFolder> folder;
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
  auto folder = prepareRunFolder(c);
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
                  add(Tag<FrameRecord>{}, "frames", s.frames),
                  add(Tag<capture::CaptureRecord>{}, "capture", s.capture),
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
          -> core::Result<std::unique_ptr<audio::StreamInput>> {
        auto s = network::NetworkAudioSource::open(net, rate_hz);
        if (!s) return s.error();
        return std::unique_ptr<audio::StreamInput>(std::move(*s));
      },
      telemetry);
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

  const bool network_camera =
      rc.camera == RunCamera::kSource && config.camera.source == capture::CameraSource::kNetwork;
  auto streams = openStreams(config.telemetry, network_camera);
  if (!streams) return streams.error();
  if (streams->writer) streams->writer->writeRunConfig(effectiveConfigToml(config));

  auto loaded_calibration = capture::cameraCalibration(config.camera);
  if (!loaded_calibration) return loaded_calibration.error();
  core::StereoCalibration calibration = std::move(*loaded_calibration);

  // Robot side: link, feedback, then the pose loop (which may command at once).
  auto link = robotlink::openRobotLink(config.robot, streams->commands);
  if (!link) return link.error();
  const Eigen::Isometry3d T_flange_camera = tracking::cameraToolFrame(config.mapping);
  core::PoseHistory camera_history(4096);
  core::PoseHistory head_history(4096);
  core::LatestValue<core::Pose> recentres;
  FeedbackLoop feedback(**link, T_flange_camera, camera_history, streams->robot_state);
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
  RobotLoopParts parts;
  parts.source = std::move(*source);
  parts.prediction = config.prediction;
  parts.mapping = config.mapping;
  parts.safety = config.safety;
  parts.prediction_enabled = rc.prediction;
  parts.loop_rate_hz = rc.pose_loop_hz;
  auto robot_loop = RobotLoop::start(std::move(parts), **link, head_history, recentres,
                                     streams->head_pose, streams->robot_target);
  if (!robot_loop) return robot_loop.error();
  if (rc.engage_at_start) (*robot_loop)->command(OperatorCommand::kEngage);

  // Camera: the simulated cell's virtual camera, or a capture source, into one mailbox.
  capture::FrameMailbox mailbox;
  mailbox.setTelemetry(streams->capture);
  std::unique_ptr<capture::StereoSource> camera;
  std::function<std::string()> network_status;
  if (network_camera) {
    // The robot node's stream: frames arrive stamped in this process's clock (shared clock).
    auto opened = network::NetworkSource::open(config.network, config.camera.width_px,
                                               config.camera.height_px, streams->network);
    if (!opened) return opened.error();
    // The stream's size is camera.width_px x height_px (the node's frames); a model of another
    // size (the full-size Ovrvision one, a virtual camera scaled down) is scaled to it.
    const int eye_w = config.camera.width_px / 2;
    if (calibration.left.intrinsics.width_px != eye_w)
      calibration = core::scaledCalibration(
          calibration, double(eye_w) / double(calibration.left.intrinsics.width_px));
    const network::NetworkSource* net = opened->get();
    network_status = [net] { return net->hudLine(); };
    camera = std::move(*opened);
  } else if (rc.camera == RunCamera::kVirtual) {
    // The simulated camera renders (and the display then reads) a scaled copy of the model.
    calibration = core::scaledCalibration(calibration, rc.virtual_camera_scale);
    const int cell_px =
        std::max(4, 2 * static_cast<int>(std::lround(0.5 * config.camera.synthetic.code_cell_px *
                                                     std::max(rc.virtual_camera_scale, 0.6))));
    simcell::VirtualCameraOptions vo;
    vo.fps_hz = rc.virtual_camera_fps_hz;
    vo.render_threads = rc.virtual_camera_threads;
    vo.code_cell_px = cell_px;
    vo.use_gl = rc.virtual_camera_renderer == VirtualCameraRenderer::kGl;
    vo.shader_dir = config.renderer.shader_dir;
    camera = std::make_unique<simcell::VirtualCameraSource>(calibration, camera_history, vo);
  } else {
    auto opened = capture::openSource(config.camera);
    if (!opened) return opened.error();
    camera = std::move(*opened);
  }
  camera->start(mailbox);

  auto sound = startSound(config, streams->audio);
  if (!sound) return sound.error();

  RenderLoopParts rp{config,       calibration,     **link,
                     **robot_loop, *camera,         mailbox,
                     head_history, camera_history,  recentres,
                     sound->get(), streams->frames, tuning_file,
                     openxr_head,  network_status,  telemetryStatus(streams->writer.get())};
  auto summary = runRenderLoop(rp, hooks);

  // What the camera last said, before it is stopped.
  const capture::SourceStatus camera_status = camera->status();

  // Orderly shutdown: camera first (it reads the feedback), then the pose loop (it tells the
  // link to hold), then the link; the telemetry writer flushes last.
  camera->stop();
  robot_loop->reset();
  if (summary) {
    summary->robot_status = (*link)->statusLine();
    summary->camera_status =
        camera->name() + ": " + capture::sourceStateName(camera_status.state) +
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
