// renderer/xr_target.h — an OpenXR session as the display loop's target (display.mode =
// "openxr"; renderer/display_target.h): the graphics context (headless EGL or a GLX mirror
// window, xr_graphics.h), the session (xr_display.h), both eyes side by side in one swapchain
// drawn with lens-free eye geometry that follows the runtime's fields of view, and the HUD panel
// the runtime composites as a quad layer.
//
// Pacing: beginFrame blocks in xrWaitFrame; the predicted display time is the runtime's.
// showing: the session is VISIBLE or FOCUSED. kWait: the session is not running (not yet READY,
// or stopped while the headset sleeps). kEnd: the runtime asked to exit, the session was lost,
// or the mirror window was closed.
// Threads: as XrDisplay (its locateHead and readEnable from any thread while the target lives).
#pragma once

#include <functional>
#include <memory>

#include "core/camera_model.h"
#include "core/result.h"
#include "renderer/display_target.h"
#include "renderer/image.h"
#include "renderer/renderer_config.h"

namespace periscope::renderer {

struct XrTargetOptions {
  DisplayConfig display;  // openxr_graphics, openxr_space, openxr_resolution_scale, openxr_layer
  RendererConfig renderer;
  bool hud = false;  // a HUD panel as a quad layer over the eyes
  // The HUD panel as read back from its swapchain image each time it is redrawn (5 Hz), before
  // the runtime gets it; empty: never read back.
  std::function<void(const RgbImage&)> on_hud_readback;
};

// Errors: no runtime, no HMD, the runtime lacks what the session needs (one line naming the
// OpenXR call and its result), the mirror window cannot open, the distortion cannot be set up.
core::Result<std::unique_ptr<DisplayTarget>> openXrTarget(
    const XrTargetOptions& options, const core::StereoCalibration& calibration);

}  // namespace periscope::renderer
