// renderer/x11/x11_screenshot.h — a GLFW window on the X server: its pixels read back, its id.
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
// The window's X11 id, for a client that selects the window's events on a connection of its
// own (0: not on X11, or this build has no X11).
unsigned long x11WindowIdOf(GLFWwindow* window);

}  // namespace periscope::renderer
