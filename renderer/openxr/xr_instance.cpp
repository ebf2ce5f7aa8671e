// renderer/openxr/xr_instance.cpp — instance, system, session and spaces of an OpenXR display.
#include "renderer/openxr/xr_instance.h"

#include <algorithm>
#include <array>
#include <cstring>

#include "renderer/openxr/xr_result.h"

namespace periscope::renderer {

namespace {

bool listed(const std::vector<XrExtensionProperties>& exts, const char* name) {
  return std::any_of(exts.begin(), exts.end(), [&](const XrExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

}  // namespace

// The instance extensions this display needs; a missing one gets a plain reason listing what the
// runtime has, before anything is created.
core::Result<std::vector<const char*>> requiredExtensions(bool egl) {
  std::uint32_t n = 0;
  if (XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, 0, &n, nullptr); XR_FAILED(r))
    return core::Error{xrCallError("xrEnumerateInstanceExtensionProperties", r)};
  std::vector<XrExtensionProperties> exts(n, {XR_TYPE_EXTENSION_PROPERTIES, nullptr, {}, 0});
  if (XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, n, &n, exts.data());
      XR_FAILED(r))
    return core::Error{xrCallError("xrEnumerateInstanceExtensionProperties", r)};
  std::vector<const char*> wanted{XR_KHR_OPENGL_ENABLE_EXTENSION_NAME,
                                  XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME};
  if (egl) wanted.insert(wanted.begin(), XR_MNDX_EGL_ENABLE_EXTENSION_NAME);
  for (const char* w : wanted) {
    if (listed(exts, w)) continue;
    std::string have;
    for (const auto& e : exts) have += std::string(have.empty() ? "" : ", ") + e.extensionName;
    return core::Error{std::string("OpenXR runtime lacks ") + w + " (" +
                       (egl ? "headless OpenGL needs XR_MNDX_egl_enable; "
                              "display.openxr_graphics = \"glx\" needs only XR_KHR_opengl_enable"
                            : "OpenGL on a GLX window needs XR_KHR_opengl_enable") +
                       "; the runtime lists: " + have + ")"};
  }
  return wanted;
}

// The instance and its head-mounted system; `description`: "runtime 1.2.3, system".
core::Status createInstance(const XrDisplayOptions& options, const std::vector<const char*>& exts,
                            XrInstance& instance, XrSystemId& system, std::string& description) {
  auto ici = xrStruct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
  std::strncpy(ici.applicationInfo.applicationName, options.application_name.c_str(),
               XR_MAX_APPLICATION_NAME_SIZE - 1);
  ici.applicationInfo.applicationVersion = 1;
  std::strncpy(ici.applicationInfo.engineName, "Periscope", XR_MAX_ENGINE_NAME_SIZE - 1);
  ici.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
  ici.enabledExtensionCount = static_cast<std::uint32_t>(exts.size());
  ici.enabledExtensionNames = exts.data();
  if (XrResult r = xrCreateInstance(&ici, &instance); XR_FAILED(r))
    return core::Error{xrCallError("xrCreateInstance", r)};

  auto ip = xrStruct<XrInstanceProperties>(XR_TYPE_INSTANCE_PROPERTIES);
  xrGetInstanceProperties(instance, &ip);
  auto sgi = xrStruct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
  sgi.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
  if (XrResult r = xrGetSystem(instance, &sgi, &system); XR_FAILED(r))
    return core::Error{xrCallError("xrGetSystem(head-mounted display)", r)};
  auto sp = xrStruct<XrSystemProperties>(XR_TYPE_SYSTEM_PROPERTIES);
  xrGetSystemProperties(instance, system, &sp);
  description = std::string(ip.runtimeName) + " " +
                std::to_string(XR_VERSION_MAJOR(ip.runtimeVersion)) + "." +
                std::to_string(XR_VERSION_MINOR(ip.runtimeVersion)) + "." +
                std::to_string(XR_VERSION_PATCH(ip.runtimeVersion)) + ", " + sp.systemName;
  return {};
}

core::Status instanceProc(XrInstance instance, const char* name, PFN_xrVoidFunction& fn) {
  if (XrResult r = xrGetInstanceProcAddr(instance, name, &fn); XR_FAILED(r) || !fn)
    return core::Error{
        xrCallError(("xrGetInstanceProcAddr(" + std::string(name) + ")").c_str(), r)};
  return {};
}

// The current context's OpenGL version against the runtime's minimum.
core::Status checkGlRequirements(XrInstance instance, XrSystemId system) {
  PFN_xrGetOpenGLGraphicsRequirementsKHR gl_requirements = nullptr;
  if (auto st = instanceProc(instance, "xrGetOpenGLGraphicsRequirementsKHR", gl_requirements); !st)
    return st;
  auto req = xrStruct<XrGraphicsRequirementsOpenGLKHR>(XR_TYPE_GRAPHICS_REQUIREMENTS_OPENGL_KHR);
  if (XrResult r = gl_requirements(instance, system, &req); XR_FAILED(r))
    return core::Error{xrCallError("xrGetOpenGLGraphicsRequirementsKHR", r)};
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (XR_MAKE_VERSION(major, minor, 0) < req.minApiVersionSupported)
    return core::Error{"OpenXR runtime needs OpenGL " +
                       std::to_string(XR_VERSION_MAJOR(req.minApiVersionSupported)) + "." +
                       std::to_string(XR_VERSION_MINOR(req.minApiVersionSupported)) +
                       "; the context is " + std::to_string(major) + "." + std::to_string(minor)};
  return {};
}

// A session on `gl`: its EGL (XR_MNDX_egl_enable) or GLX (Xlib) binding.
core::Status createSession(XrInstance instance, XrSystemId system, const XrGlContext& gl,
                           XrSession& session) {
  const bool egl = gl.api == XrGlContext::Api::kEgl;
  auto egl_binding = xrStruct<XrGraphicsBindingEGLMNDX>(XR_TYPE_GRAPHICS_BINDING_EGL_MNDX);
  egl_binding.getProcAddress = eglGetProcAddress;
  egl_binding.display = static_cast<EGLDisplay>(gl.display);
  egl_binding.config = static_cast<EGLConfig>(gl.config);
  egl_binding.context = static_cast<EGLContext>(gl.context);
  auto glx_binding =
      xrStruct<XrGraphicsBindingOpenGLXlibKHR>(XR_TYPE_GRAPHICS_BINDING_OPENGL_XLIB_KHR);
  glx_binding.xDisplay = static_cast<Display*>(gl.display);
  glx_binding.glxDrawable = gl.drawable;
  glx_binding.glxContext = static_cast<GLXContext>(gl.context);
  auto sci = xrStruct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);
  sci.next = egl ? static_cast<const void*>(&egl_binding) : static_cast<const void*>(&glx_binding);
  sci.systemId = system;
  if (XrResult r = xrCreateSession(instance, &sci, &session); XR_FAILED(r))
    return core::Error{
        xrCallError(egl ? "xrCreateSession(OpenGL on EGL)" : "xrCreateSession(OpenGL on GLX)", r)};
  gl.make_current();  // a runtime may leave its own context current
  return {};
}

// The reference space (local or stage) and the VIEW space (the head).
core::Status createSpaces(XrSession session, OpenXrSpace reference_space, XrSpace& reference,
                          XrSpace& view) {
  auto rci = xrStruct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
  rci.poseInReferenceSpace.orientation.w = 1;
  rci.referenceSpaceType = reference_space == OpenXrSpace::kStage ? XR_REFERENCE_SPACE_TYPE_STAGE
                                                                  : XR_REFERENCE_SPACE_TYPE_LOCAL;
  const std::string name(core::enumName(kOpenXrSpaceNames, reference_space));
  if (XrResult r = xrCreateReferenceSpace(session, &rci, &reference); XR_FAILED(r))
    return core::Error{xrCallError(("xrCreateReferenceSpace(" + name + ")").c_str(), r)};
  rci.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_VIEW;
  if (XrResult r = xrCreateReferenceSpace(session, &rci, &view); XR_FAILED(r))
    return core::Error{xrCallError("xrCreateReferenceSpace(view)", r)};
  return {};
}

// The runtime's recommended eye image size times `scale`, within [16, its maximum].
core::Status eyeImageSize(XrInstance instance, XrSystemId system, double scale, int& width_px,
                          int& height_px) {
  std::uint32_t view_count = 0;
  if (XrResult r =
          xrEnumerateViewConfigurationViews(instance, system, kViewType, 0, &view_count, nullptr);
      XR_FAILED(r))
    return core::Error{xrCallError("xrEnumerateViewConfigurationViews(stereo)", r)};
  if (view_count != 2)
    return core::Error{"OpenXR runtime has " + std::to_string(view_count) +
                       " views in its stereo configuration, not 2"};
  std::array<XrViewConfigurationView, 2> vcv{};
  for (auto& v : vcv) v.type = XR_TYPE_VIEW_CONFIGURATION_VIEW;
  xrEnumerateViewConfigurationViews(instance, system, kViewType, 2, &view_count, vcv.data());
  const auto scaled = [&](std::uint32_t px, std::uint32_t max_px) {
    const auto s = static_cast<std::uint32_t>(px * scale + 0.5);
    return static_cast<int>(std::clamp<std::uint32_t>(s, 16, std::max<std::uint32_t>(16, max_px)));
  };
  width_px = scaled(vcv[0].recommendedImageRectWidth, vcv[0].maxImageRectWidth);
  height_px = scaled(vcv[0].recommendedImageRectHeight, vcv[0].maxImageRectHeight);
  return {};
}

}  // namespace periscope::renderer
