// renderer/xr_graphics.h — the GL context an OpenXR session renders with: headless EGL, or a
// GLX window that mirrors both eyes on the desktop (display.openxr_graphics).
//
// Threads: the render thread, as XrDisplay. The context is current on it after open.
#pragma once

#include <memory>
#include <string>

#include "core/result.h"
#include "renderer/headless_context.h"
#include "renderer/window.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

class XrGraphics {
 public:
  // "egl": a HeadlessContext; "glx": a window `mirror_width_px` wide (both eyes side by side,
  // square each), not vsync'd: the runtime paces the frames (xrWaitFrame), not the desktop.
  static core::Result<std::unique_ptr<XrGraphics>> open(OpenXrGraphics graphics,
                                                        int mirror_width_px);
  const XrGlContext& context() const { return context_; }
  // Between XrDisplay::beginFrame and endFrame: both eyes into the mirror window (if any).
  void copyToMirror(XrDisplay& display);
  // After endFrame: shows the mirror's copy; true once its window was closed or Escape pressed.
  bool presentMirror();
  // The mirror window's X11 id, for the stop and enable key watchers; 0 headless.
  unsigned long mirrorX11WindowId() const;

 private:
  XrGraphics() = default;
  std::unique_ptr<HeadlessContext> headless_;
  std::unique_ptr<Window> mirror_;
  XrGlContext context_;
};

}  // namespace periscope::renderer
