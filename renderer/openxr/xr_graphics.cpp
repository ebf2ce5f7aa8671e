// renderer/openxr/xr_graphics.cpp — headless EGL or a GLX mirror window for an OpenXR session.
#include "renderer/xr_graphics.h"

#include "renderer/frame_timing.h"
#include "renderer/x11/x11_screenshot.h"

namespace periscope::renderer {

core::Result<std::unique_ptr<XrGraphics>> XrGraphics::open(OpenXrGraphics graphics,
                                                           int mirror_width_px) {
  std::unique_ptr<XrGraphics> g(new XrGraphics());  // private constructor
  if (graphics == OpenXrGraphics::kGlx) {
    WindowOptions wo;
    wo.width_px = mirror_width_px;
    wo.height_px = mirror_width_px / 2;
    wo.vsync = false;
    wo.title = "Periscope (OpenXR mirror)";
    auto w = Window::open(wo);
    if (!w)
      return core::Error{"openxr with display.openxr_graphics = \"glx\": " + w.error().message};
    g->mirror_ = std::move(*w);
    auto c = xrGlContext(*g->mirror_);
    if (!c) return c.error();
    g->context_ = *c;
    return g;
  }
  auto gl = HeadlessContext::create();
  if (!gl) return gl.error();
  g->headless_ = std::move(*gl);
  g->headless_->makeCurrent();
  g->context_ = xrGlContext(*g->headless_);
  return g;
}

void XrGraphics::copyToMirror(XrDisplay& display) {
  if (mirror_) display.mirrorTo(mirror_->framebufferWidthPx(), mirror_->framebufferHeightPx());
}

bool XrGraphics::presentMirror() {
  if (!mirror_) return false;
  FrameTiming mirror_timing;  // the desktop's copy: not vsync'd, never holds up the runtime
  mirror_->swap(mirror_timing);
  return mirror_->pollClose();
}

unsigned long XrGraphics::mirrorX11WindowId() const {
  return mirror_ ? x11WindowIdOf(mirror_->glfwHandle()) : 0;
}

}  // namespace periscope::renderer
