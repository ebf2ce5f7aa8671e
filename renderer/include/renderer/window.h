// renderer/window.h — a GLFW window with a GL 3.3 core context: windowed, or fullscreen on a
// monitor chosen by name or index (the headset is an extra monitor).
//
// Threads: open, draw, swap and poll on one thread (GLFW wants the main thread). The window's
// context is current on that thread after open(). swap() records when the swap returned on
// core::Clock and whether a refresh was missed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "renderer/frame_timing.h"
#include "renderer/image.h"

struct GLFWwindow;

namespace periscope::renderer {

struct WindowOptions {
  bool fullscreen = false;
  std::string monitor;  // fullscreen: a monitor name, or its index ("1"); empty = primary
  int width_px = 1920;  // windowed size
  int height_px = 1080;
  bool vsync = true;
  double refresh_hz = 75;  // used when the monitor does not report its rate
  std::string title = "Periscope";
};

class Window {
 public:
  // Errors: no display, no such monitor (the message lists those present), no GL 3.3 context.
  static core::Result<std::unique_ptr<Window>> open(const WindowOptions& options);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  // Processes window events; true once the user closed the window or pressed Escape.
  bool pollClose();
  // Binds the window's framebuffer for drawing.
  void bindFramebuffer();
  // Presents the frame and fills timing.swap_ns and timing.missed_vsync.
  void swap(FrameTiming& timing);
  // The picture on screen now, read back from the X server (not from GL), row 0 at the top.
  // Errors when the window is not on an X11 display.
  core::Status screenshot(RgbImage& out);

  int framebufferWidthPx() const;
  int framebufferHeightPx() const;
  const std::string& monitorName() const { return monitor_name_; }  // empty when windowed
  GLFWwindow* glfwHandle() const;  // for the HUD's input and ImGui backend

  // "index: name (WxH @ Hz)" per connected monitor; needs a display.
  static core::Result<std::vector<std::string>> listMonitors();

 private:
  struct State;
  explicit Window(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
  std::string monitor_name_;
};

}  // namespace periscope::renderer
