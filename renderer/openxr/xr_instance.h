// renderer/openxr/xr_instance.h — the steps of XrDisplay::create before its swapchains, in order:
// the extensions, the instance and system, extension functions, the GL requirements, the session
// on a GL context, its spaces and the eye image size. Each error is one line naming the call.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "renderer/openxr/xr_handles.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

// The instance extensions this display needs; a missing one gets a plain reason listing what the
// runtime has, before anything is created.
core::Result<std::vector<const char*>> requiredExtensions(bool egl);
// The instance and its head-mounted system; `description`: "runtime 1.2.3, system".
core::Status createInstance(const XrDisplayOptions& options, const std::vector<const char*>& exts,
                            XrInstance& instance, XrSystemId& system, std::string& description);
// An instance function by name (an extension's).
core::Status instanceProc(XrInstance instance, const char* name, PFN_xrVoidFunction& fn);
template <class Fn>
core::Status instanceProc(XrInstance instance, const char* name, Fn& fn) {
  PFN_xrVoidFunction f = nullptr;
  if (auto st = instanceProc(instance, name, f); !st) return st;
  fn = reinterpret_cast<Fn>(f);
  return {};
}
// The current context's OpenGL version against the runtime's minimum.
core::Status checkGlRequirements(XrInstance instance, XrSystemId system);
// A session on `gl`: its EGL (XR_MNDX_egl_enable) or GLX (Xlib) binding.
core::Status createSession(XrInstance instance, XrSystemId system, const XrGlContext& gl,
                           XrSession& session);
// The reference space (local or stage) and the VIEW space (the head).
core::Status createSpaces(XrSession session, OpenXrSpace reference_space, XrSpace& reference,
                          XrSpace& view);
// The runtime's recommended eye image size times `scale`, within [16, its maximum].
core::Status eyeImageSize(XrInstance instance, XrSystemId system, double scale, int& width_px,
                          int& height_px);

}  // namespace periscope::renderer
