// renderer/x11/x11_screenshot_unavailable.cpp — window screenshots in a build without Xlib.
#include "renderer/x11/x11_screenshot.h"

namespace periscope::renderer {

core::Status grabX11Window(GLFWwindow* /*window*/, int& /*width_px*/, int& /*height_px*/,
                           std::vector<std::uint8_t>& /*rgb*/) {
  return core::Error{
      "screenshot: this build of Periscope has no X11 support (configured with "
      "PERISCOPE_WITH_X11=OFF); rebuild with libx11-dev installed"};
}

}  // namespace periscope::renderer
