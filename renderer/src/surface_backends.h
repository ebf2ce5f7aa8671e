// renderer/src/surface_backends.h — the two Surface implementations openSurface() chooses from.
#pragma once

#include <memory>
#include <string>

#include "core/result.h"
#include "renderer/renderer_config.h"
#include "renderer/surface.h"

namespace periscope::renderer {

// display.mode "windowed" or "fullscreen": a GLFW window (window_surface.cpp).
core::Result<std::unique_ptr<Surface>> openWindowSurface(const DisplayConfig& display,
                                                         const std::string& title);
// display.mode "headless": EGL and an offscreen framebuffer (headless_surface.cpp).
core::Result<std::unique_ptr<Surface>> openHeadlessSurface(const DisplayConfig& display);

}  // namespace periscope::renderer
