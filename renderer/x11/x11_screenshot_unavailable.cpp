// renderer/x11/x11_screenshot_unavailable.cpp — window screenshots in a build without Xlib.
#include "renderer/x11/x11_screenshot.h"

namespace periscope::renderer {

core::Status grabX11Window(GLFWwindow* /*window*/, int& /*width_px*/, int& /*height_px*/,
                           std::vector<std::uint8_t>& /*rgb*/) {
  return core::Error{
      "screenshot: this build of Periscope has no X11 support (configured with "
      "PERISCOPE_WITH_X11=OFF); rebuild with libx11-dev installed"};
}

unsigned long x11WindowIdOf(GLFWwindow* /*window*/) {
  return 0;  // no X11: the render loop reads the stop key itself
}

}  // namespace periscope::renderer
