// renderer/src/window_surface.cpp — the window Surface: a GLFW window (windowed or fullscreen),
// its key presses as events, vsync'd swaps and screenshots from the X server.
#include <GL/glew.h>
// glew.h before GLFW so GLFW does not pull in another GL header first.
#include <GLFW/glfw3.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <vector>

#include "renderer/src/surface_backends.h"
#include "renderer/window.h"
#include "renderer/x11/x11_screenshot.h"

namespace periscope::renderer {
namespace {

Key keyOf(int glfw_key) {
  if (glfw_key >= GLFW_KEY_A && glfw_key <= GLFW_KEY_Z)
    return static_cast<Key>(static_cast<int>(Key::kA) + (glfw_key - GLFW_KEY_A));
  switch (glfw_key) {
    case GLFW_KEY_SPACE:
      return Key::kSpace;
    case GLFW_KEY_ESCAPE:
      return Key::kEscape;
    case GLFW_KEY_UP:
      return Key::kUp;
    case GLFW_KEY_DOWN:
      return Key::kDown;
    case GLFW_KEY_LEFT:
      return Key::kLeft;
    case GLFW_KEY_RIGHT:
      return Key::kRight;
    default:
      return Key::kOther;
  }
}

class WindowSurface final : public Surface {
 public:
  WindowSurface(std::unique_ptr<Window> window, double refresh_hz, std::string description)
      : Surface(window->framebufferWidthPx(), window->framebufferHeightPx(), refresh_hz,
                std::move(description)),
        window_(std::move(window)) {
    pending_.reserve(64);
    drained_.reserve(64);
    // GLFW's key callback queues every press; the HUD's ImGui backend installs no callbacks.
    GLFWwindow* w = window_->glfwHandle();
    glfwSetWindowUserPointer(w, this);
    glfwSetKeyCallback(w, &WindowSurface::onKey);
  }
  ~WindowSurface() override {
    GLFWwindow* w = window_->glfwHandle();
    glfwSetKeyCallback(w, nullptr);
    glfwSetWindowUserPointer(w, nullptr);
  }
  WindowSurface(const WindowSurface&) = delete;
  WindowSurface& operator=(const WindowSurface&) = delete;

  SurfaceEvents pollEvents() override {
    SurfaceEvents e;
    e.close_requested = window_->pollClose();
    drained_.swap(pending_);
    pending_.clear();
    e.keys = drained_;
    // A tap of Escape inside one frame closes too (pollClose sees only a key still held).
    if (std::find(drained_.begin(), drained_.end(), Key::kEscape) != drained_.end()) {
      glfwSetWindowShouldClose(window_->glfwHandle(), GLFW_TRUE);
      e.close_requested = true;
    }
    return e;
  }
  void beginFrame() override {
    window_->bindFramebuffer();
    glViewport(0, 0, widthPx(), heightPx());
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  void present(FrameTiming& timing) override { window_->swap(timing); }
  void waitForNextRefresh() override {}
  core::Status readBack(RgbImage& out) override { return window_->screenshot(out); }
  Window* window() override { return window_.get(); }
  unsigned long x11WindowId() const override { return x11WindowIdOf(window_->glfwHandle()); }

 private:
  static void onKey(GLFWwindow* w, int key, int /*scancode*/, int action, int /*mods*/) {
    auto* self = static_cast<WindowSurface*>(glfwGetWindowUserPointer(w));
    if (self && action == GLFW_PRESS && key >= 0) self->pending_.push_back(keyOf(key));
  }
  std::unique_ptr<Window> window_;
  std::vector<Key> pending_, drained_;
};

}  // namespace

core::Result<std::unique_ptr<Surface>> openWindowSurface(const DisplayConfig& d,
                                                         const std::string& title) {
  WindowOptions wo;
  wo.fullscreen = d.mode == renderer::DisplayMode::kFullscreen;
  wo.monitor = d.monitor;
  wo.width_px = d.window_width_px;
  wo.height_px = d.window_height_px;
  wo.vsync = d.vsync;
  wo.refresh_hz = d.refresh_hz;
  wo.title = title;
  auto w = Window::open(wo);
  if (!w) {
    return core::Error{w.error().message + " (display.mode = \"" +
                       std::string(core::enumName(kDisplayModeNames, d.mode)) +
                       "\"; without a display use --headless, or set DISPLAY)"};
  }
  const std::string where =
      wo.fullscreen ? "fullscreen on " + (*w)->monitorName() : std::string("window");
  const std::string description = where + " " + std::to_string((*w)->framebufferWidthPx()) + "x" +
                                  std::to_string((*w)->framebufferHeightPx());
  auto s = std::make_unique<WindowSurface>(std::move(*w), d.refresh_hz, description);
  spdlog::info("display: {}", s->description());
  return std::unique_ptr<Surface>(std::move(s));
}

}  // namespace periscope::renderer
