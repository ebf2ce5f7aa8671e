// renderer/openxr/xr_gl_binding.cpp — the OpenGL context a session binds to: the headless EGL
// context, or a GLFW window's GLX context on X11.
#include <GL/glew.h>
#define GLFW_EXPOSE_NATIVE_X11
#define GLFW_EXPOSE_NATIVE_GLX
#include <GLFW/glfw3.h>
#include <GLFW/glfw3native.h>

#include "renderer/openxr/xr_platform.h"
#include "renderer/window.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

XrGlContext xrGlContext(HeadlessContext& gl) {
  XrGlContext c;
  c.api = XrGlContext::Api::kEgl;
  c.display = gl.eglDisplay();
  c.config = gl.eglConfig();
  c.context = gl.eglContext();
  c.make_current = [&gl] { gl.makeCurrent(); };
  return c;
}

core::Result<XrGlContext> xrGlContext(Window& window) {
  GLFWwindow* w = window.glfwHandle();
  XrGlContext c;
  c.api = XrGlContext::Api::kGlx;
  c.display = glfwGetX11Display();
  c.context = glfwGetGLXContext(w);
  c.drawable = glfwGetGLXWindow(w);
  if (!c.display || !c.context || !c.drawable)
    return core::Error{
        "openxr: the GLX binding needs a window on X11 with a GLX context "
        "(display.openxr_graphics = \"egl\" needs no display server)"};
  c.make_current = [w] { glfwMakeContextCurrent(w); };
  return c;
}

}  // namespace periscope::renderer
