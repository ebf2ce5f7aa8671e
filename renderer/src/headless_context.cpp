// renderer/src/headless_context.cpp — EGL surfaceless / device / default display, GL 3.3 core.
#include "renderer/headless_context.h"

#include <GL/glew.h>
// glew.h first: it must come before any other GL header.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <string>

namespace periscope::renderer {
namespace {

std::string eglErrorText(const char* step) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
  return std::string("EGL ") + step + " failed (error " + code + ")";
}

bool hasExtension(const char* list, const char* name) {
  if (!list) return false;
  const std::string all = std::string(" ") + list + " ";
  return all.find(std::string(" ") + name + " ") != std::string::npos;
}

// Returns an initialised display and its platform name, or EGL_NO_DISPLAY.
EGLDisplay openDisplay(std::string& platform) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLint major = 0, minor = 0;
  if (get_platform_display && hasExtension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
      platform = "EGL surfaceless";
      return d;
    }
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (get_platform_display && query_devices && hasExtension(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint count = 0;
    if (query_devices(8, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
          platform = "EGL device " + std::to_string(i);
          return d;
        }
      }
    }
  }
  EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
    platform = "EGL default display";
    return d;
  }
  return EGL_NO_DISPLAY;
}

}  // namespace

core::Result<std::unique_ptr<HeadlessContext>> HeadlessContext::create() {
  std::string platform;
  EGLDisplay display = openDisplay(platform);
  if (display == EGL_NO_DISPLAY)
    return core::Error{eglErrorText("display initialisation (surfaceless, device and default)")};
  std::unique_ptr<HeadlessContext> ctx(new HeadlessContext());  // private constructor
  ctx->display_ = display;
  if (!eglBindAPI(EGL_OPENGL_API)) return core::Error{eglErrorText("eglBindAPI(OpenGL)")};
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n_configs = 0;
  eglChooseConfig(display, config_attribs, &config, 1, &n_configs);
  const bool no_config = n_configs < 1;
  if (no_config &&
      !hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_no_config_context"))
    return core::Error{eglErrorText("eglChooseConfig (no OpenGL config)")};
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    3,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, no_config ? EGL_NO_CONFIG_KHR : config,
                                        EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) return core::Error{eglErrorText("eglCreateContext(GL 3.3 core)")};
  ctx->context_ = context;
  ctx->config_ = no_config ? nullptr : config;
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
    return core::Error{eglErrorText("eglMakeCurrent without a surface")};
  if (auto st = loadGlFunctions(); !st) return st.error();
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  ctx->description_ =
      platform + ", " + (renderer ? renderer : "?") + ", GL " + (version ? version : "?");
  return ctx;
}

HeadlessContext::~HeadlessContext() {
  if (!display_) return;
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_) eglDestroyContext(display_, context_);
  // The display is left initialised: EGL displays are per process and shared by later contexts.
}

void HeadlessContext::makeCurrent() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
}

void HeadlessContext::releaseCurrent() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

core::Status loadGlFunctions() {
  glewExperimental = GL_TRUE;  // core profiles need it for GLEW 2.2 to load everything
  const GLenum err = glewInit();
  if (err != GLEW_OK && err != GLEW_ERROR_NO_GLX_DISPLAY)
    return core::Error{std::string("GLEW could not load GL: ") +
                       reinterpret_cast<const char*>(glewGetErrorString(err))};
  if (!glGenVertexArrays || !glMapBufferRange)
    return core::Error{"GLEW loaded no GL 3.3 entry points for this context"};
  glGetError();  // GLEW's probing may leave GL_INVALID_ENUM on core profiles
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33)
    return core::Error{"GL " + std::to_string(major) + "." + std::to_string(minor) +
                       " context; Periscope needs 3.3 core"};
  return {};
}

}  // namespace periscope::renderer
