// renderer/src/x11_screenshot.h — reads a GLFW window's pixels back from the X server (private).
// Kept apart from other code: Xlib's macros (Status, None, Bool) clash with ordinary names.
#pragma once

#include <cstdint>
#include <vector>

struct GLFWwindow;

namespace periscope::renderer {

// The window's contents as the X server shows them, RGB8 rows from the top. False when the
// window is not on an X11 display or the server refuses the read.
bool grabX11Window(GLFWwindow* window, int& width_px, int& height_px,
                   std::vector<std::uint8_t>& rgb);

}  // namespace periscope::renderer
