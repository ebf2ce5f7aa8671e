// renderer/display_target.h — what the one display loop of `periscope run` draws to, in the
// manner of Monado's comp_target: the target paces the frames (it gives each one its predicted
// display time), acquires the image, knows the eyes' geometry and presents. Two targets:
//   - a Surface (window or headless, renderer/surface.h; openSurfaceTarget below), paced by the
//     window's vsync or the emulated refresh, its display time from a DisplayClock;
//   - an OpenXR session (renderer/xr_target.h), paced and located by the runtime (xrWaitFrame).
// Each owns the distortion pass for its eye geometry (FrameDrawer) and its HUD.
//
// A frame, on the loop's thread:
//   pollEvents() -> kFrame: beginFrame() -> [setHud()] -> drawEyes() -> endFrame()
//                   -> waitForNextRefresh();   kWait: no frame now;   kEnd: the loop ends.
// The loop uploads camera frames through drawer() (once canUpload()) between beginFrame and
// drawEyes.
//
// Threads: create, use and destroy on one thread (the GL context's; GLFW wants the main thread).
// locateHead() on any thread while the target lives.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/camera_model.h"
#include "core/pose.h"
#include "core/result.h"
#include "renderer/distortion_renderer.h"
#include "renderer/frame_drawer.h"
#include "renderer/frame_timing.h"
#include "renderer/image.h"
#include "renderer/lens_model.h"
#include "renderer/renderer_config.h"
#include "renderer/surface.h"

namespace periscope::renderer {

class XrDisplay;

enum class TargetState {
  kFrame,  // draw a frame now
  kWait,   // no frame wanted now (OpenXR: the session is not running); poll again soon
  kEnd,    // the window was closed, the session ended or failed (TargetEvents::failure)
};

// What happened on the target since the previous pollEvents().
struct TargetEvents {
  TargetState state = TargetState::kFrame;
  // The operator can see the view: always on a window or headless surface; OpenXR: the session
  // is VISIBLE or FOCUSED. `not_showing` says why not ("stopping", the session's error).
  bool showing = true;
  std::string not_showing;
  std::span<const Key> keys;           // presses, oldest first; valid until the next pollEvents
  std::optional<core::Error> failure;  // with kEnd: the target failed (the run ends with it)
};

// One frame as the loop sees it, from beginFrame.
struct TargetFrame {
  bool should_render = true;  // the target wants pixels for this frame
  bool views_valid = true;    // both eyes' orientations are known (OpenXR: tracked)
  core::TimestampNs predicted_display_ns = 0;  // core::Clock
  core::TimestampNs begun_ns = 0;              // when beginFrame returned
  // The target's own head at the predicted display time (OpenXR's VIEW space); nullopt on a
  // surface, and while untracked.
  std::optional<core::Pose> head;
};

class DisplayTarget {
 public:
  virtual ~DisplayTarget() = default;

  // Window or session events, the HUD's key requests (lens tuning, save), and whether to draw.
  virtual TargetEvents pollEvents() = 0;
  // Paces the frame (OpenXR: xrWaitFrame) and gives its display time and views; binds the
  // acquired image, cleared black. After kFrame only. An error ends the run.
  virtual core::Status beginFrame(TargetFrame& frame) = 0;
  // The distortion pass for this target's eyes; upload camera frames to it only when
  // canUpload() (OpenXR: once the runtime has said the eyes' fields of view).
  virtual FrameDrawer& drawer() = 0;
  virtual bool canUpload() const = 0;
  // The HUD's newest status lines (the loop rebuilds them at 5 Hz); a target without a HUD
  // ignores them. The views point into the caller's strings, which outlive the next call.
  virtual void setHud(std::span<const std::string_view> lines) = 0;
  // Draws the uploaded camera frame through the distortion, reprojected by `delta_R` (optical
  // frame, ray_captured = delta_R * ray_desired). Only when the frame should render, the views
  // are valid and the drawer is ready with a frame.
  virtual void drawEyes(const TargetFrame& frame, const Eigen::Matrix3d& delta_R) = 0;
  // Draws the HUD, presents (or submits) the frame and fills timing.swap_ns (core::Clock, when
  // the frame left) and timing.missed_vsync (a late present, or a failed submit: logged once per
  // distinct reason, the loop goes on). With `readback`, also the picture shown (OpenXR: the left
  // eye), row 0 at the top; returns whether `readback` was filled.
  virtual bool endFrame(const TargetFrame& frame, FrameTiming& timing, RgbImage* readback) = 0;
  // Headless: sleeps to the emulated display's next refresh; the others have waited already.
  virtual void waitForNextRefresh() = 0;

  // The HUD line of the target itself ("OPENXR: focused, ..."); "" for a surface.
  virtual std::string statusLine() const = 0;
  // The display's own latency after the present, added to each frame's latency figures (a
  // surface's display.display_latency_ms; 0 where the predicted display time already has it).
  virtual core::DurationNs displayLatencyNs() const = 0;
  // The window's X11 id for the stop and enable key watchers (0: none, or not on X11).
  virtual unsigned long x11WindowId() const = 0;
  virtual std::string description() const = 0;  // "window 1280x800", "OpenXR Monado ..."
  // The OpenXR session behind this target (its head locator, controller enable, counts);
  // nullptr for a surface.
  virtual XrDisplay* xrDisplay() { return nullptr; }
};

struct SurfaceTargetOptions {
  DisplayConfig display;
  HmdConfig hmd;  // the headset profile, drawn at the surface's size
  RendererConfig renderer;
  bool hud = false;  // a window's HUD starts shown (H toggles it); headless has none
  core::DurationNs display_latency_ns = 0;  // scan-out after the present (run.display_latency_ms)
  // Where the HUD's S key saves the lens tuning; nullopt: S warns that it cannot.
  std::optional<std::filesystem::path> tuning_file;
  std::string title = "Periscope";
};

// The surface of display.mode "windowed", "fullscreen" or "headless" as a target. Errors as
// openSurface, an unknown headset profile, or a distortion that cannot be set up.
core::Result<std::unique_ptr<DisplayTarget>> openSurfaceTarget(
    const SurfaceTargetOptions& options, const core::StereoCalibration& calibration);

}  // namespace periscope::renderer
