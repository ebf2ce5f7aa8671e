// app/src/run/render_loop_parts.h — what the display loop of `periscope run` (render_loop.h)
// draws from, and the RunControl it hands the hooks. Its own header so that the view solver, the
// target wiring and the summary need no loop.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "app/src/app_config.h"
#include "app/src/run/run_hooks.h"
#include "core/camera_model.h"
#include "core/frame_mailbox.h"
#include "core/pose_history.h"
#include "core/stereo_source.h"
#include "core/telemetry.h"
#include "robotlink/robot_link.h"
#include "teleop/head_tracker.h"
#include "teleop/robot_loop.h"
#include "tracking/head_locator.h"

namespace periscope::audio {
class AudioSupervisor;
}

namespace periscope::app::run {

class StopRelay;

// Non-owning: everything outlives the render loop.
struct RenderLoopParts {
  const AppConfig& config;
  const core::StereoCalibration& calibration;
  robotlink::RobotLink& link;
  teleop::RobotLoop& robot_loop;
  core::StereoSource& camera;
  core::FrameMailbox& mailbox;
  teleop::HeadTracker& head;  // the loop is its display reader (teleop/head_tracker.h)
  const core::PoseHistory& camera_history;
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
  // Where the window key and joystick stop inputs send a stop (run_session.cpp sets it).
  StopRelay* stops = nullptr;
};

// The render thread's RunControl: commands go to the robot loop, which
// acts on an emergency stop at once; quit and reprojection are read by the loop every frame.
class LoopControl final : public RunControl {
 public:
  explicit LoopControl(teleop::RobotLoop& loop) : loop_(loop) {}
  void command(teleop::OperatorCommand c) override { loop_.command(c); }
  void quit() override { quit_ = true; }
  void setReprojection(bool on) override { reprojection_ = on; }
  const teleop::RobotLoopStatus& robotStatus() const override { return status_; }

  teleop::RobotLoop& loop_;
  teleop::RobotLoopStatus status_;
  bool quit_ = false;
  bool reprojection_ = true;
};

}  // namespace periscope::app::run
