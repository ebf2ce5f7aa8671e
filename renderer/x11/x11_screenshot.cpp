// renderer/x11/x11_screenshot.cpp — XGetImage of a GLFW window (what is really on the screen).
#include "renderer/x11/x11_screenshot.h"

#include <GLFW/glfw3.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

// GLFW's X11 native access (glfw3native.h), declared here because that header also wants the
// Xrandr development headers, which nothing else needs.
extern "C" {
Display* glfwGetX11Display(void);
::Window glfwGetX11Window(GLFWwindow* window);
}

namespace periscope::renderer {

// core::Result<void> spelled out: Xlib defines a macro named Status.
core::Result<void> grabX11Window(GLFWwindow* window, int& width_px, int& height_px,
                                 std::vector<std::uint8_t>& rgb) {
  Display* display = glfwGetX11Display();
  const ::Window xwindow = glfwGetX11Window(window);
  if (!display || !xwindow) return core::Error{"screenshot: the window is not on an X11 display"};
  XSync(display, False);
  XWindowAttributes attrs;
  if (!XGetWindowAttributes(display, xwindow, &attrs))
    return core::Error{"screenshot: XGetWindowAttributes failed"};
  XImage* image = XGetImage(display, xwindow, 0, 0, static_cast<unsigned>(attrs.width),
                            static_cast<unsigned>(attrs.height), AllPlanes, ZPixmap);
  if (!image) return core::Error{"screenshot: XGetImage failed"};
  width_px = attrs.width;
  height_px = attrs.height;
  rgb.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3);
  // Channel positions from the visual's masks (24-bit TrueColor on Xvfb and real servers).
  auto shift = [](unsigned long mask) {
    int s = 0;
    while (mask && !(mask & 1)) mask >>= 1, ++s;
    return s;
  };
  const int rs = shift(image->red_mask), gs = shift(image->green_mask),
            bs = shift(image->blue_mask);
  for (int y = 0; y < height_px; ++y)
    for (int x = 0; x < width_px; ++x) {
      const unsigned long p = XGetPixel(image, x, y);
      std::uint8_t* o =
          rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
                        static_cast<std::size_t>(x)) *
                           3;
      o[0] = static_cast<std::uint8_t>((p & image->red_mask) >> rs);
      o[1] = static_cast<std::uint8_t>((p & image->green_mask) >> gs);
      o[2] = static_cast<std::uint8_t>((p & image->blue_mask) >> bs);
    }
  XDestroyImage(image);
  return {};
}

unsigned long x11WindowIdOf(GLFWwindow* window) {
  return static_cast<unsigned long>(glfwGetX11Window(window));
}

}  // namespace periscope::renderer
