// teleop/display_loop.h — the display loop of `periscope run`, the one in the tree: one
// displayed frame per iteration on the run's display target (renderer/display_target.h: a
// window, headless, or an OpenXR session), paced by the target: newest camera frame, the head
// predicted to the frame's display time, reprojection against the camera's pose at capture
// (view_solver.h), the distortion pass, the HUD's status lines (status_text.h), present, the
// frames.csv record.
//
// Runs on the calling thread (the target's GL thread; GLFW wants the main thread) until quit,
// the target ends (window closed, session exited), SIGINT/SIGTERM or `seconds`. Never blocks on
// the robot, the camera or the disk: it only reads mailboxes and pose histories. Without a new
// camera frame it redraws the last one (or black with the HUD's "no signal") so the display
// keeps refreshing. When the target stops showing the view (an OpenXR session no longer
// visible), the arm disengages until the operator engages again. It starts no thread: the stop
// and enable inputs are the caller's, started on the target's window before the loop.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/frame_mailbox.h"
#include "core/pose_history.h"
#include "core/result.h"
#include "core/stereo_source.h"
#include "core/telemetry.h"
#include "renderer/display_target.h"
#include "renderer/image.h"
#include "robotlink/robot_link.h"
#include "teleop/frame_record.h"
#include "teleop/head_tracker.h"
#include "teleop/operator_command.h"
#include "teleop/robot_loop.h"

namespace periscope::teleop {

// What a caller of the loop (a test, the experiment runner) can do from inside it.
class RunControl {
 public:
  virtual ~RunControl() = default;
  virtual void command(OperatorCommand c) = 0;
  virtual void quit() = 0;
  virtual void setReprojection(bool on) = 0;
  virtual const RobotLoopStatus& robotStatus() const = 0;  // as of this frame
};

struct RunHooks {
  // After every frame's present, on the render thread.
  std::function<void(const FrameRecord&, RunControl&)> on_frame;
  // Every `readback_every` frames (0: never), the displayed image as read back from GL.
  int readback_every = 0;
  std::function<void(const renderer::RgbImage&, const FrameRecord&)> on_readback;
  // display.mode = "openxr": the HUD panel as read back from its swapchain image each time it
  // is redrawn (5 Hz), before the runtime gets it for the quad layer.
  std::function<void(const renderer::RgbImage&)> on_hud_readback = nullptr;
};

// Non-owning: everything outlives the loop.
struct DisplayLoopParts {
  renderer::DisplayTarget& target;
  robotlink::RobotLink& link;
  RobotLoop& robot_loop;
  core::StereoSource& camera;
  core::FrameMailbox& mailbox;
  HeadTracker& head;  // the loop is its display reader (head_tracker.h)
  const core::PoseHistory& camera_history;
  core::TelemetryStream* frames_csv = nullptr;  // nullable
  bool reprojection = true;                     // at start (P toggles it)
  bool prediction = true;                       // run.prediction
  double seconds = 0;                           // run.seconds; 0: until stopped
  // The target tracks the head the pose source reads (pose.source = "openxr").
  bool head_from_target = false;
  // The stop-input thread reads Space itself: the loop's keys do not stop a second time.
  bool space_watched = false;
  std::vector<std::string> unlocked_limits = {};  // safety.allow_unsafe_limits: the HUD's red line
  // The HUD's lines from elsewhere (any thread; empty functions: no such line): the sound
  // ("AUDIO: "), a network camera ("NETWORK: "), why the recording stopped ("TELEMETRY: "), and
  // what an OpenXR controller enable is bound to (added to the target's line in hold-to-run).
  std::function<std::string()> audio_status = {}, network_status = {}, telemetry_status = {},
                               controller_text = {};
};

// What the loop saw, for the run's summary.
struct DisplayLoopResult {
  double seconds = 0;
  std::uint64_t camera_frames_shown = 0;
  std::uint64_t reprojected_frames = 0;
  std::uint64_t frames_without_capture_pose = 0;
  RobotLoopStatus robot;  // as of the last frame
};

// `on_record`: every frame's record and the target's display latency, after the present (the
// run's statistics). Errors: the target failed (its reason), or the GPU pass could not be made.
core::Result<DisplayLoopResult> runDisplayLoop(
    DisplayLoopParts& parts, const RunHooks& hooks,
    const std::function<void(const FrameRecord&, core::DurationNs)>& on_record);

}  // namespace periscope::teleop
