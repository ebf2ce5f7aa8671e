// renderer/headless_context.h — an offscreen GL 3.3 core context through EGL (no window, no X).
//
// Tries, in order: Mesa's surfaceless platform (llvmpipe or a Mesa GPU driver), the EGL device
// platform (NVIDIA's headless path), then the default display. The context is made current on
// the creating thread and draws into framebuffer objects only (see offscreen_target.h).
#pragma once

#include <memory>
#include <string>

#include "core/result.h"

namespace periscope::renderer {

class HeadlessContext {
 public:
  // Errors name the EGL step that failed and its EGL error code.
  static core::Result<std::unique_ptr<HeadlessContext>> create();
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  void makeCurrent();
  // Leaves the calling thread with no current context, so another thread may make this one
  // current (a context is current on at most one thread).
  void releaseCurrent();
  const std::string& description() const { return description_; }  // platform, GL renderer
  // The raw EGL handles (EGLDisplay, EGLConfig or EGL_NO_CONFIG_KHR, EGLContext), for an
  // OpenXR runtime that renders with the same context (XR_MNDX_egl_enable).
  void* eglDisplay() const { return display_; }
  void* eglConfig() const { return config_; }
  void* eglContext() const { return context_; }

 private:
  HeadlessContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  void* config_ = nullptr;   // EGLConfig; null with EGL_KHR_no_config_context
  std::string description_;
};

// After a context is current: loads GL entry points through GLEW once per process and checks
// the version is at least 3.3. Debian's GLEW returns GLEW_ERROR_NO_GLX_DISPLAY on an EGL
// context though every entry point is loaded; that is treated as success.
core::Status loadGlFunctions();

}  // namespace periscope::renderer
