// app/src/run/render_loop.h — the render thread of `periscope run`: newest camera frame, head
// orientation predicted for the frame's display time, reprojection against the camera's pose at
// capture, single-pass distortion, HUD, present, frames.csv.
//
// Composed of a display clock (renderer/display_clock.h), a view solver (view_solver.h: which
// frame, which head, which reprojection) and the draw on a renderer::Surface (window or
// headless; renderer/surface.h) or the OpenXR display (openxr_render_loop.h).
// Runs on the calling thread (GLFW wants the main thread) until quit, the window closes,
// SIGINT/SIGTERM or run.seconds. Never blocks on the robot, the camera or the disk: it only
// reads mailboxes and pose histories. Without a new camera frame it redraws the last one (or
// black with the HUD's "no signal") so the display keeps refreshing.
#pragma once

#include <functional>
#include <string>

#include "app/src/app_config.h"
#include "app/src/run/robot_loop.h"
#include "app/src/run/run_session.h"
#include "app/src/run/view_solver.h"
#include "capture/frame_mailbox.h"
#include "capture/stereo_source.h"
#include "core/camera_model.h"
#include "core/pose_history.h"
#include "renderer/frame_timing.h"
#include "robotlink/robot_link.h"
#include "tracking/head_locator.h"
#include "tracking/head_mapping.h"
#include "tracking/pose_predictor.h"

namespace periscope::audio {
class AudioSupervisor;
}

namespace periscope::app::run {

// Non-owning: everything outlives the render loop.
struct RenderLoopParts {
  const AppConfig& config;
  const core::StereoCalibration& calibration;
  robotlink::RobotLink& link;
  RobotLoop& robot_loop;
  capture::StereoSource& camera;
  capture::FrameMailbox& mailbox;
  const core::PoseHistory& head_history;
  const core::PoseHistory& camera_history;
  core::LatestValue<core::Pose>& recentres;
  audio::AudioSupervisor* audio;                     // nullable
  core::TelemetryStream* frames_csv;                 // nullable
  std::optional<std::filesystem::path> tuning_file;  // where S saves the lens tuning
  // display.mode = "openxr": where the session's head locator goes for pose.source = "openxr".
  std::shared_ptr<tracking::HeadLocatorSlot> openxr_head = nullptr;
  // camera.source = "network": the HUD's NETWORK line (clock offset and its uncertainty, loss,
  // dropped strangers); empty otherwise. Any thread.
  std::function<std::string()> network_status = nullptr;
  // The HUD's TELEMETRY line: why the recording stopped (disk full, file too big); empty while
  // it records. Any thread.
  std::function<std::string()> telemetry_status = nullptr;
};

// The render thread's RunControl (both display paths): commands go to the robot loop, which
// acts on an emergency stop at once; quit and reprojection are read by the loop every frame.
class LoopControl final : public RunControl {
 public:
  explicit LoopControl(RobotLoop& loop) : loop_(loop) {}
  void command(OperatorCommand c) override { loop_.command(c); }
  void quit() override { quit_ = true; }
  void setReprojection(bool on) override { reprojection_ = on; }
  const RobotLoopStatus& robotStatus() const override { return status_; }

  RobotLoop& loop_;
  RobotLoopStatus status_;
  bool quit_ = false;
  bool reprojection_ = true;
};

core::Result<RunSummary> runRenderLoop(RenderLoopParts& parts, const RunHooks& hooks);

// The frame's CPU and GPU stage times (upload_ms, draw_ms, gpu_ms) into its record.
void recordStageTimes(FrameRecord& rec, const renderer::FrameTiming& timing);
// The summary of a render loop's frames (both display paths).
RunSummary summarizeRun(const RenderLoopParts& parts, const RunStatsCollector& stats,
                        core::TimestampNs start_ns, const ViewSolver& solver,
                        const RobotLoopStatus& robot);

}  // namespace periscope::app::run
