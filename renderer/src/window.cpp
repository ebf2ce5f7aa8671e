// renderer/src/window.cpp — GLFW window, monitor choice, swap timing and screenshots.
#include "renderer/window.h"

#include <GL/glew.h>
// glew.h before GLFW so GLFW does not pull in another GL header first.
#include <GLFW/glfw3.h>

#include <cctype>
#include <string>

#include "core/clock.h"
#include "renderer/headless_context.h"
#include "renderer/x11/x11_screenshot.h"

namespace periscope::renderer {
namespace {

std::string glfwErrorText() {
  const char* description = nullptr;
  const int code = glfwGetError(&description);
  return std::string(description ? description : "unknown error") + " (GLFW error " +
         std::to_string(code) + ")";
}

// GLFW is initialised once per process and stays so; glfwInit is idempotent.
core::Status initGlfw() {
  if (glfwInit() != GLFW_TRUE) return core::Error{"cannot initialise GLFW: " + glfwErrorText()};
  return {};
}

bool allDigits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

std::string describeMonitor(int index, GLFWmonitor* m) {
  const GLFWvidmode* mode = glfwGetVideoMode(m);
  std::string s = std::to_string(index) + ": " + glfwGetMonitorName(m);
  if (mode)
    s += " (" + std::to_string(mode->width) + "x" + std::to_string(mode->height) + " @ " +
         std::to_string(mode->refreshRate) + " Hz)";
  return s;
}

}  // namespace

struct Window::State {
  GLFWwindow* window = nullptr;
  VsyncMonitor vsync{75};
  ~State() {
    if (window) glfwDestroyWindow(window);
  }
};

Window::Window(std::unique_ptr<State> state) : state_(std::move(state)) {}
Window::~Window() = default;

core::Result<std::vector<std::string>> Window::listMonitors() {
  if (auto st = initGlfw(); !st) return st.error();
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  std::vector<std::string> out;
  for (int i = 0; i < count; ++i) out.push_back(describeMonitor(i, monitors[i]));
  return out;
}

core::Result<std::unique_ptr<Window>> Window::open(const WindowOptions& o) {
  if (auto st = initGlfw(); !st) return st.error();
  GLFWmonitor* monitor = nullptr;
  std::string monitor_name;
  double refresh_hz = o.refresh_hz;
  int width = o.width_px, height = o.height_px;
  if (o.fullscreen) {
    int count = 0;
    GLFWmonitor** monitors = glfwGetMonitors(&count);
    if (count == 0) return core::Error{"fullscreen: no monitor connected"};
    if (o.monitor.empty()) {
      monitor = glfwGetPrimaryMonitor();
    } else if (allDigits(o.monitor)) {
      const int i = std::stoi(o.monitor);
      if (i < count) monitor = monitors[i];
    } else {
      for (int i = 0; i < count; ++i)
        if (o.monitor == glfwGetMonitorName(monitors[i])) monitor = monitors[i];
    }
    if (!monitor) {
      std::string present;
      for (int i = 0; i < count; ++i) present += (i ? "; " : "") + describeMonitor(i, monitors[i]);
      return core::Error{"fullscreen: no monitor '" + o.monitor + "'; connected: " + present};
    }
    monitor_name = glfwGetMonitorName(monitor);
    if (const GLFWvidmode* mode = glfwGetVideoMode(monitor)) {
      width = mode->width;
      height = mode->height;
      if (mode->refreshRate > 0) refresh_hz = mode->refreshRate;
      glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
    }
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  auto state = std::make_unique<State>();
  state->window = glfwCreateWindow(width, height, o.title.c_str(), monitor, nullptr);
  if (!state->window)
    return core::Error{"cannot open a " + std::to_string(width) + "x" + std::to_string(height) +
                       " GL 3.3 core window: " + glfwErrorText()};
  glfwMakeContextCurrent(state->window);
  glfwSwapInterval(o.vsync ? 1 : 0);
  if (auto st = loadGlFunctions(); !st) return st.error();
  state->vsync = VsyncMonitor(refresh_hz);
  std::unique_ptr<Window> w(new Window(std::move(state)));  // private constructor
  w->monitor_name_ = monitor_name;
  return w;
}

bool Window::pollClose() {
  glfwPollEvents();
  if (glfwGetKey(state_->window, GLFW_KEY_ESCAPE) == GLFW_PRESS)
    glfwSetWindowShouldClose(state_->window, GLFW_TRUE);
  return glfwWindowShouldClose(state_->window) == GLFW_TRUE;
}

void Window::bindFramebuffer() {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void Window::swap(FrameTiming& timing) {
  glfwSwapBuffers(state_->window);
  timing.swap_ns = core::Clock::nowNs();
  timing.missed_vsync = state_->vsync.onSwap(timing.swap_ns);
}

core::Status Window::screenshot(RgbImage& out) {
  glFinish();  // the last swap's picture has reached the server
  int w = 0, h = 0;
  if (auto grabbed = grabX11Window(state_->window, w, h, out.rgb); !grabbed.ok()) return grabbed;
  out.width_px = w;
  out.height_px = h;
  return {};
}

GLFWwindow* Window::glfwHandle() const {
  return state_->window;
}

int Window::framebufferWidthPx() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(state_->window, &w, &h);
  return w;
}
int Window::framebufferHeightPx() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(state_->window, &w, &h);
  return h;
}

}  // namespace periscope::renderer
