// renderer/x11/x11_screenshot.h — reads a GLFW window's pixels back from the X server (private).
// Kept apart from other code: Xlib's macros (Status, None, Bool) clash with ordinary names.
#pragma once

#include <cstdint>
#include <vector>

#include "core/result.h"

struct GLFWwindow;

namespace periscope::renderer {

// The window's contents as the X server shows them, RGB8 rows from the top. An error when the
// window is not on an X11 display, the server refuses the read, or this build has no X11.
core::Status grabX11Window(GLFWwindow* window, int& width_px, int& height_px,
                           std::vector<std::uint8_t>& rgb);

}  // namespace periscope::renderer
