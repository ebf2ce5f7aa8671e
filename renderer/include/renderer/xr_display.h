// renderer/xr_display.h — an OpenXR session as a display: instance, OpenGL binding,
// one side-by-side swapchain for both eyes, the frame loop and the session life-cycle.
//
// The runtime (Monado on Linux) owns the headset: its display timing (xrWaitFrame gives the
// predicted display time), lens distortion and its own late reprojection. Periscope renders
// each eye undistorted into its half of the swapchain and submits a projection layer.
//
// Threads: create, pollEvents, beginFrame, endFrame, readBackEye and the destructor on the
// thread whose GL context (the HeadlessContext passed to create) is current. locateHead(),
// readEnable() and enableBinding() may be called from any thread while the XrDisplay lives (the
// pose loop and the enable-input thread call them; whoever shares the display must stop those
// calls before destroying it). The OpenXR spec marks no parameter of xrLocateSpace,
// xrSyncActions or xrGetActionStateBoolean as externally synchronized, so these may run beside
// the frame calls; the display serializes its own action reads.
//
// Times: every core::TimestampNs here is core::Clock (CLOCK_MONOTONIC); XrTime values are
// converted with XR_KHR_convert_timespec_time. Poses use the HMD frame of docs/frames.md
// (x right, y up, z back, millimetres), which is OpenXR's own axis convention.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/pose.h"
#include "core/result.h"
#include "renderer/headless_context.h"
#include "renderer/image.h"
#include "renderer/renderer_config.h"
#include "renderer/xr_hud_quad.h"

namespace periscope::renderer {

struct XrDisplayOptions {
  OpenXrSpace reference_space = OpenXrSpace::kLocal;
  std::string application_name = "Periscope";
  double resolution_scale = 1.0;  // of the runtime's recommended eye image size, (0.05, 4]
  // The HUD's own swapchain, composited as a quad layer over the eyes' projection layer
  // (0: no HUD). Its place in the view: `hud_quad`.
  int hud_width_px = 0, hud_height_px = 0;
  XrHudQuad hud_quad = defaultHudQuad();
};

class Window;

// The OpenGL context a session renders with: Periscope's headless EGL context
// (XR_MNDX_egl_enable, no display server needed) or a window's GLX context on X11
// (XR_KHR_opengl_enable's Xlib binding, what every Linux runtime offers).
struct XrGlContext {
  enum class Api { kEgl, kGlx };
  Api api = Api::kEgl;
  void* display = nullptr;             // EGLDisplay, or the X Display*
  void* config = nullptr;              // EGLConfig (GLX: unused)
  void* context = nullptr;             // EGLContext, or GLXContext
  unsigned long drawable = 0;          // GLX: the window's GLXWindow
  std::function<void()> make_current;  // a runtime may leave its own context current
};
XrGlContext xrGlContext(HeadlessContext& gl);
// Errors when the window is not on X11 (Wayland, no display).
core::Result<XrGlContext> xrGlContext(Window& window);

// OpenXR's session states, in life-cycle order.
enum class XrPhase {
  kIdle,
  kReady,
  kSynchronized,
  kVisible,
  kFocused,
  kStopping,
  kLossPending,
  kExiting,
};
const char* xrPhaseName(XrPhase phase);

// Hold-to-run's controller enable (the "enable" action: trigger or squeeze), one hand as one
// reading saw it. kUnavailable is every state in which nobody can be said to hold it: the
// session not FOCUSED (xrSyncActions returned XR_SESSION_NOT_FOCUSED, or the display is not in
// kFocused), no action set, the hand's input inactive (no controller, or it went away), any
// error. kReleased: the hand's input active, not pressed. kPressed: active and pressed.
enum class XrHandEnable { kUnavailable, kReleased, kPressed };
struct XrEnableReading {
  std::array<XrHandEnable, 2> hands{XrHandEnable::kUnavailable, XrHandEnable::kUnavailable};
};  // left, right

// One eye's view at the predicted display time, from xrLocateViews.
struct XrEyeView {
  core::Pose pose;  // eye in the reference space (HMD frame axes, mm)
  // Field of view: tangent-free angles as OpenXR gives them (left and down negative), rad.
  double angle_left_rad = 0, angle_right_rad = 0, angle_up_rad = 0, angle_down_rad = 0;
};

struct XrFrame {
  bool should_render = false;                  // the runtime wants pixels for this frame
  bool views_valid = false;                    // both eye orientations are tracked
  core::TimestampNs predicted_display_ns = 0;  // core::Clock
  core::DurationNs predicted_period_ns = 0;
  std::array<XrEyeView, 2> eyes;
  std::optional<core::Pose> head;  // the VIEW space at the predicted display time
};

// What beginFrame/endFrame did so far (read at exit).
struct XrFrameCounts {
  std::uint64_t frames_begun = 0;
  std::uint64_t frames_submitted = 0;  // xrEndFrame returned success
  std::uint64_t frames_rendered = 0;   // with a projection layer (should_render)
  std::uint64_t views_located = 0;     // xrLocateViews gave valid orientations
  std::uint64_t hud_layers = 0;        // of frames_rendered, those that carried the HUD quad
};

class XrDisplay {
 public:
  // Creates the instance (XR_MNDX_egl_enable + XR_KHR_opengl_enable for its requirements call,
  // XR_KHR_convert_timespec_time), the HMD system, a session on `gl` (current on this thread),
  // the reference and VIEW spaces and one swapchain two eye views wide. Errors are one line
  // naming the OpenXR call and its result, or what the runtime lacks (it lists extensions).
  static core::Result<std::unique_ptr<XrDisplay>> create(const XrDisplayOptions& options,
                                                         const XrGlContext& gl);
  static core::Result<std::unique_ptr<XrDisplay>> create(const XrDisplayOptions& options,
                                                         HeadlessContext& gl) {
    return create(options, xrGlContext(gl));
  }
  // Ends a running session tidily (xrRequestExitSession, frames until STOPPING, xrEndSession)
  // within about a second, then destroys every handle.
  ~XrDisplay();
  XrDisplay(const XrDisplay&) = delete;
  XrDisplay& operator=(const XrDisplay&) = delete;

  // Drains the event queue: begins the session at READY, ends it at STOPPING. Errors when the
  // session is lost (LOSS_PENDING) or the instance goes away; exitRequested() after EXITING.
  core::Status pollEvents();
  XrPhase phase() const { return phase_; }
  XrPhase furthestPhase() const { return furthest_; }  // kFocused beats kVisible beats ...
  bool running() const { return running_; }            // between xrBeginSession and xrEndSession
  bool exitRequested() const { return exit_requested_; }
  // Asks the runtime to end the session (the operator quit); the frame loop goes on until
  // pollEvents sees STOPPING and then EXITING.
  void requestExit();

  // xrWaitFrame (blocks until the runtime wants the next frame) and xrBeginFrame; when the
  // runtime wants pixels, the eye views and an acquired swapchain image bound as the draw
  // framebuffer and cleared black (viewport: the whole swapchain, left eye in the left half, GL
  // origin bottom-left).
  // Only while running().
  core::Status beginFrame(XrFrame& frame);
  // Releases the image and calls xrEndFrame with one projection layer whose views carry
  // `layer_eyes` (normally frame.eyes; the runtime reprojects from those poses to the real
  // ones), or no layer when the frame was not to be rendered. Fills submit_ns (core::Clock,
  // after xrEndFrame returned).
  core::Status endFrame(const XrFrame& frame, const std::array<XrEyeView, 2>& layer_eyes,
                        core::TimestampNs& submit_ns);
  // The acquired image's half for `eye`, read back (row 0 at the top). Between beginFrame and
  // endFrame of a frame that should render.
  void readBackEye(int eye, RgbImage& out);
  // Copies the acquired image (both eyes) into the default framebuffer's (0, 0, w, h): the GLX
  // window's mirror of what the headset gets. Between beginFrame and endFrame, as readBackEye.
  void mirrorTo(int width_px, int height_px);

  // The HUD panel (when options.hud_width_px > 0): beginHud acquires its next image and binds it
  // as the draw framebuffer (viewport: the panel); endHud releases it, and from then on every
  // frame with a projection layer carries the quad with the newest released panel (it need not
  // be redrawn each frame). Only while running(); readBackHud between the two (row 0 at top).
  bool hasHud() const { return hud_w_px_ > 0; }
  core::Status beginHud();
  void readBackHud(RgbImage& out);
  core::Status endHud();
  int hudWidthPx() const { return hud_w_px_; }
  int hudHeightPx() const { return hud_h_px_; }

  int eyeWidthPx() const { return eye_w_px_; }
  int eyeHeightPx() const { return eye_h_px_; }
  const std::string& description() const { return description_; }  // runtime, system
  const XrFrameCounts& counts() const { return counts_; }

  // The VIEW space in the reference space at core::Clock time `t_ns` (the runtime predicts or
  // interpolates); nullopt while untracked or without a running session. Thread-safe.
  std::optional<core::Pose> locateHead(core::TimestampNs t_ns) const;

  // The controller enable now: xrSyncActions on the enable action set, then the action's state
  // on each hand (renderer/openxr/xr_actions.cpp). Thread-safe (calls are serialized). On Monado
  // a 1 kHz poll of it cost the polling thread 0.27 s of CPU in 7 s (about 40 us a reading with
  // the wake-up, 4 % of a core; the loaded 2-core machine, 2026-12-25). Not FOCUSED, no action set,
  // any error: both hands kUnavailable; a hand with no active input: kUnavailable (never held).
  XrEnableReading readEnable() const;
  // What the enable action is bound to, from xrGetCurrentInteractionProfile once the runtime
  // reports it ("left valve/index_controller, right valve/index_controller"); "" while no hand
  // has a profile; "unavailable: <why>" if the action set could not be made. Thread-safe.
  std::string enableBinding() const;
  bool hasEnableAction() const;  // the action set is attached (fixed after create)

 private:
  struct Handles;
  XrDisplay();
  core::Status handleStateChange(int state);
  // The controller enable's action set, attached once; without one (a runtime with none of its
  // profiles) the display still runs and readEnable() is kUnavailable, with a warning.
  void makeEnableActions();
  void updateEnableBinding();  // render thread: after attach and on a profile change
  std::unique_ptr<Handles> xr_;
  XrPhase phase_ = XrPhase::kIdle;
  XrPhase furthest_ = XrPhase::kIdle;
  bool running_ = false;
  bool exit_requested_ = false;
  bool image_acquired_ = false;
  bool hud_acquired_ = false;
  bool hud_released_ = false;  // a panel image exists for the quad layer
  int eye_w_px_ = 0, eye_h_px_ = 0;
  int hud_w_px_ = 0, hud_h_px_ = 0;
  XrHudQuad hud_quad_;
  std::string description_;
  XrFrameCounts counts_;
  std::vector<std::uint8_t> rows_;  // read-back staging
};

}  // namespace periscope::renderer
