// renderer/src/surface.cpp — openSurface(): display.mode to the window or headless surface.
#include "renderer/surface.h"

#include "renderer/src/surface_backends.h"

namespace periscope::renderer {

core::Result<std::unique_ptr<Surface>> openSurface(const DisplayConfig& display,
                                                   const std::string& title) {
  if (display.mode == renderer::DisplayMode::kHeadless) return openHeadlessSurface(display);
  if (display.mode == renderer::DisplayMode::kWindowed ||
      display.mode == renderer::DisplayMode::kFullscreen)
    return openWindowSurface(display, title);
  return core::Error{"display.mode = \"" +
                     std::string(core::enumName(kDisplayModeNames, display.mode)) +
                     "\" is not a surface (windowed, fullscreen or headless)"};
}

}  // namespace periscope::renderer
