// app/src/camera_registry.cpp — the table of camera openers and the one call that picks one.
#include "app/src/camera_registry.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "capture/calibration_file.h"
#include "capture/open_source.h"
#include "network/network_source.h"
#include "simcell/virtual_camera_source.h"

namespace periscope::app {
namespace {

using Opener = core::Result<OpenedCamera> (*)(const AppConfig&, const CameraRequest&);

std::string sourceName(capture::CameraSource s) {
  return "camera.source = \"" + std::string(core::enumName(capture::kCameraSourceNames, s)) + "\"";
}

std::string commandName(CameraUse use) {
  return "`periscope " + std::string(core::enumName(kCameraUseNames, use)) + "`";
}

// The simulated cell's camera options, from [run] and [camera]. The frame code shrinks with the
// picture, as the full-size camera's would if scaled down, but stays even (drawFrameCode's
// rule), at least 4 px and no smaller than at scale 0.6, so that a small picture's code still
// decodes after the display's resampling.
simcell::VirtualCameraOptions virtualCameraOptions(const AppConfig& config,
                                                   const CameraRequest& request) {
  const run::RunConfig& rc = config.run;
  simcell::VirtualCameraOptions o;
  o.fps_hz = rc.virtual_camera_fps_hz;
  o.render_threads = rc.virtual_camera_threads;
  o.code_cell_px =
      std::max(4, 2 * static_cast<int>(std::lround(0.5 * config.camera.synthetic.code_cell_px *
                                                   std::max(rc.virtual_camera_scale, 0.6))));
  o.use_gl = rc.virtual_camera_renderer == run::VirtualCameraRenderer::kGl;
  o.shader_dir = config.renderer.shader_dir;
  o.on_frame_pose = request.on_frame_pose;
  return o;
}

// uvc, pair, file, synthetic: capture's own.
core::Result<OpenedCamera> openCaptureSource(const AppConfig& config,
                                             const CameraRequest& request) {
  OpenedCamera out;
  if (request.use == CameraUse::kRun) {
    auto model = capture::cameraCalibration(config.camera);
    if (!model) return model.error();
    out.model = std::move(*model);
  }
  auto opened = capture::openSource(config.camera);
  if (!opened) return opened.error();
  out.source = std::move(*opened);
  out.fps_hz = config.camera.fps_hz;
  return out;
}

// network: the robot node's stream, its frames stamped in this process's clock (shared clock).
core::Result<OpenedCamera> openNetworkStream(const AppConfig& config,
                                             const CameraRequest& request) {
  if (request.use == CameraUse::kRobotNode)
    return core::Error{sourceName(capture::CameraSource::kNetwork) +
                       " is the robot node's stream to the headset: " + commandName(request.use) +
                       " would stream the stream; name the robot's camera (virtual, uvc, pair, "
                       "file, synthetic)"};
  OpenedCamera out;
  if (request.use == CameraUse::kRun) {
    auto model = capture::cameraCalibration(config.camera);
    if (!model) return model.error();
    // The stream's size is camera.width_px x height_px (the node's frames); a model of another
    // size (the full-size Ovrvision one, a virtual camera scaled down) is scaled to it.
    const int eye_w = config.camera.width_px / 2;
    if (model->left.intrinsics.width_px != eye_w)
      *model =
          core::scaledCalibration(*model, double(eye_w) / double(model->left.intrinsics.width_px));
    out.model = std::move(*model);
  }
  auto opened = network::NetworkSource::open(config.network, config.camera.width_px,
                                             config.camera.height_px, request.network_telemetry);
  if (!opened) return opened.error();
  const network::NetworkSource* net = opened->get();
  out.hud_line = [net] { return net->hudLine(); };
  out.source = std::move(*opened);
  out.fps_hz = config.camera.fps_hz;
  return out;
}

// virtual: the simulated cell filmed from the arm's camera pose, at a scaled copy of the model
// (ray casting is CPU work), which the display then reads too.
core::Result<OpenedCamera> openVirtualCell(const AppConfig& config, const CameraRequest& request) {
  const std::string name = sourceName(capture::CameraSource::kVirtual);
  if (request.use == CameraUse::kCalibrate)
    return core::Error{name +
                       " is the simulated cell, which holds no chessboard to calibrate from (its "
                       "camera model is camera.calibration_file's); calibrate a real camera "
                       "(uvc, pair) or a recording of one (file)"};
  if (!request.camera_poses)
    return core::Error{name + " films the simulated cell from the arm's camera pose, and " +
                       commandName(request.use) +
                       " drives no arm (`periscope run` and `periscope robot-node` do); name "
                       "another source (uvc, pair, file, synthetic, network)"};
  auto model = capture::cameraCalibration(config.camera);
  if (!model) return model.error();
  OpenedCamera out;
  out.model = core::scaledCalibration(*model, config.run.virtual_camera_scale);
  out.source = std::make_unique<simcell::VirtualCameraSource>(
      *out.model, *request.camera_poses, virtualCameraOptions(config, request));
  out.fps_hz = config.run.virtual_camera_fps_hz;
  return out;
}

struct CameraOpener {
  capture::CameraSource source;
  Opener open;
};

// One row per camera.source value, in its table's order.
constexpr std::array<CameraOpener, 6> kOpeners{{
    {capture::CameraSource::kVirtual, openVirtualCell},
    {capture::CameraSource::kUvc, openCaptureSource},
    {capture::CameraSource::kPair, openCaptureSource},
    {capture::CameraSource::kFile, openCaptureSource},
    {capture::CameraSource::kSynthetic, openCaptureSource},
    {capture::CameraSource::kNetwork, openNetworkStream},
}};

}  // namespace

std::vector<std::string> cameraSourceNames() {
  std::vector<std::string> out;
  for (const auto& o : kOpeners)
    out.emplace_back(core::enumName(capture::kCameraSourceNames, o.source));
  return out;
}

core::Result<OpenedCamera> openCamera(const AppConfig& config, const CameraRequest& request) {
  if (auto st = validateAppConfig(config); !st) return st.error();
  for (const auto& o : kOpeners)
    if (o.source == config.camera.source) return o.open(config, request);
  std::string known;
  for (const auto& n : cameraSourceNames()) known += (known.empty() ? "" : ", ") + n;
  return core::Error{"camera.source = " + std::to_string(static_cast<int>(config.camera.source)) +
                     ": no camera of that name; the known ones are " + known};
}

}  // namespace periscope::app
