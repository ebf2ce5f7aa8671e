// app/src/run/render_loop_parts.h — what `periscope run`'s display side (render_loop.h) is
// handed by the session: the parts the display loop (teleop/display_loop.h) draws from, and what
// the target wiring and the summary read. Its own header so that neither needs the loop.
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

}  // namespace periscope::app::run
