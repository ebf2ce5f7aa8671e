// app/src/camera_registry.h — every camera `camera.source` names, opened by one call for every
// command that shows, streams, records or calibrates one.
//
// A table of named openers, one per source: capture's own four (uvc, pair, file, synthetic:
// capture::openSource), the robot node's stream (network: network::NetworkSource) and the
// simulated cell's camera (virtual: simcell::VirtualCameraSource). Each opener turns the one
// configuration into its part's options, so a source means the same in `run`, `robot-node`,
// `record` and `calibrate`; where a source makes no sense for a command, it says why.
//
// It is wiring, so it sits in app/: only app/ sees capture, network and simcell together
// (capture may link neither; docs/architecture.md), and every source implements the same
// core::StereoSource, so nothing but this table needs to know them all.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/src/app_config.h"
#include "core/camera_model.h"
#include "core/enum_names.h"
#include "core/pose.h"
#include "core/pose_history.h"
#include "core/result.h"
#include "core/stereo_source.h"
#include "core/telemetry.h"

namespace periscope::app {

// The command that opens the camera: what it does with the frames decides what it needs.
enum class CameraUse {
  kRun,        // shown in the headset: the frames' camera model comes back with the source
  kRobotNode,  // streamed to the headset (network is refused: it would stream the stream)
  kRecord,     // written to a file
  kCalibrate,  // searched for a chessboard (virtual is refused: the cell holds none)
};
inline constexpr core::EnumNames<CameraUse, 4> kCameraUseNames{
    {{"run", CameraUse::kRun},
     {"robot-node", CameraUse::kRobotNode},
     {"record", CameraUse::kRecord},
     {"calibrate", CameraUse::kCalibrate}}};

// What the command can give the source beyond the configuration. Pointers are borrowed: each
// must outlive the source.
struct CameraRequest {
  CameraUse use = CameraUse::kRun;
  // virtual: the arm's camera poses it films the cell from (the run's feedback loop, the node's
  // embedded controller); null where the command drives no arm, which refuses virtual.
  const core::PoseHistory* camera_poses = nullptr;
  // virtual: each frame's camera pose, on its capture thread (robot-node --camera-pose-log).
  std::function<void(const core::Pose&)> on_frame_pose;
  core::TelemetryStream* network_telemetry = nullptr;  // network: network.csv rows; null: none
};

struct OpenedCamera {
  std::unique_ptr<core::StereoSource> source;  // opened, not started
  // The camera model of the frames it delivers ([camera]'s model, scaled to the size the
  // virtual camera renders or the network stream carries): for run, and for virtual, which
  // renders with it. Empty otherwise: record and calibrate use none, and a calibration file
  // that calibrate is about to write need not exist yet.
  std::optional<core::StereoCalibration> model;
  double fps_hz = 0;                      // the rate it delivers: camera.fps_hz or its own
  std::function<std::string()> hud_line;  // network: its HUD line (any thread); empty otherwise
};

// Opens config.camera.source for `request.use`, after validating the whole configuration (a
// caller that built the AppConfig itself gets the same rules). Errors name the key that is
// wrong, or why the source does not fit the command; a name the table lacks lists the ones
// it has.
core::Result<OpenedCamera> openCamera(const AppConfig& config, const CameraRequest& request);

// The names the table opens, in its order: what camera.source may say.
std::vector<std::string> cameraSourceNames();

}  // namespace periscope::app
