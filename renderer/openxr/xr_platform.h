// renderer/openxr/xr_platform.h — the OpenXR, EGL, GLX and GL headers the display's files share,
// in the order OpenXR's platform header needs, with Xlib's macros that collide with C++ names
// (core::Status, ...) taken back out.
#pragma once

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glew.h>
#include <GL/glx.h>
#include <X11/Xlib.h>

#define XR_USE_PLATFORM_EGL
#define XR_USE_PLATFORM_XLIB
#define XR_USE_GRAPHICS_API_OPENGL
#define XR_USE_TIMESPEC
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#undef Status
#undef None
#undef Bool
#undef Success
#undef Always
