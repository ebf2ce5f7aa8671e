// renderer/openxr/xr_display.cpp — the OpenXR session, swapchain and frame loop on EGL.
#include "renderer/xr_display.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glew.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#define GLFW_EXPOSE_NATIVE_X11
#define GLFW_EXPOSE_NATIVE_GLX
#include <GLFW/glfw3.h>
#include <GLFW/glfw3native.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <ctime>
#include <type_traits>
#include <vector>

#define XR_USE_PLATFORM_EGL
#define XR_USE_PLATFORM_XLIB
#define XR_USE_GRAPHICS_API_OPENGL
#define XR_USE_TIMESPEC
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include "renderer/openxr/xr_result.h"

// Xlib's macros that collide with C++ names (core::Status, ...).
#undef Status
#undef None
#undef Bool
#undef Success
#undef Always

#include "renderer/window.h"

namespace periscope::renderer {

const char* xrPhaseName(XrPhase phase) {
  switch (phase) {
    case XrPhase::kIdle:
      return "IDLE";
    case XrPhase::kReady:
      return "READY";
    case XrPhase::kSynchronized:
      return "SYNCHRONIZED";
    case XrPhase::kVisible:
      return "VISIBLE";
    case XrPhase::kFocused:
      return "FOCUSED";
    case XrPhase::kStopping:
      return "STOPPING";
    case XrPhase::kLossPending:
      return "LOSS_PENDING";
    case XrPhase::kExiting:
      return "EXITING";
  }
  return "?";
}

std::string xrResultName(int result) {
  switch (static_cast<XrResult>(result)) {
#define PERISCOPE_XR_RESULT_CASE(name, value) \
  case name:                                  \
    return #name;
    XR_LIST_ENUM_XrResult(PERISCOPE_XR_RESULT_CASE)
#undef PERISCOPE_XR_RESULT_CASE
        default : break;
  }
  return "XrResult " + std::to_string(result);
}

std::string xrCallError(const char* call, int result) {
  std::string text = std::string("OpenXR ") + call + " failed: " + xrResultName(result);
  switch (static_cast<XrResult>(result)) {
    case XR_ERROR_RUNTIME_UNAVAILABLE:
      text +=
          " (the loader found no OpenXR runtime: set XR_RUNTIME_JSON to a runtime manifest, "
          "e.g. Monado's, or install one as the active runtime)";
      break;
    case XR_ERROR_RUNTIME_FAILURE:
      text += " (the runtime failed; its own log says why)";
      break;
    case XR_ERROR_FORM_FACTOR_UNAVAILABLE:
      text += " (the runtime sees no headset: is it connected and powered?)";
      break;
    case XR_ERROR_SESSION_LOST:
      text += " (the runtime or headset went away)";
      break;
    case XR_ERROR_INSTANCE_LOST:
      text += " (the runtime went away)";
      break;
    default:
      break;
  }
  return text;
}

namespace {

// An OpenXR input/output struct: zeroed, with its type tag.
template <class T>
T xrStruct(XrStructureType type) {
  T s{};
  s.type = type;
  return s;
}

constexpr XrViewConfigurationType kViewType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;

XrPhase phaseOf(XrSessionState s) {
  switch (s) {
    case XR_SESSION_STATE_READY:
      return XrPhase::kReady;
    case XR_SESSION_STATE_SYNCHRONIZED:
      return XrPhase::kSynchronized;
    case XR_SESSION_STATE_VISIBLE:
      return XrPhase::kVisible;
    case XR_SESSION_STATE_FOCUSED:
      return XrPhase::kFocused;
    case XR_SESSION_STATE_STOPPING:
      return XrPhase::kStopping;
    case XR_SESSION_STATE_LOSS_PENDING:
      return XrPhase::kLossPending;
    case XR_SESSION_STATE_EXITING:
      return XrPhase::kExiting;
    default:
      return XrPhase::kIdle;
  }
}

core::Pose poseFromXr(const XrPosef& p, core::TimestampNs t_ns, bool position_valid) {
  core::Pose out;
  out.orientation =
      Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
          .normalized();
  if (position_valid) {
    out.position_mm = 1000.0 * Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  }
  out.time_ns = t_ns;
  return out;
}

XrPosef poseToXr(const core::Pose& p) {
  XrPosef out{};
  const Eigen::Quaterniond q = p.orientation.normalized();
  out.orientation = {static_cast<float>(q.x()), static_cast<float>(q.y()),
                     static_cast<float>(q.z()), static_cast<float>(q.w())};
  out.position = {static_cast<float>(p.position_mm.x() / 1000.0),
                  static_cast<float>(p.position_mm.y() / 1000.0),
                  static_cast<float>(p.position_mm.z() / 1000.0)};
  return out;
}

bool listed(const std::vector<XrExtensionProperties>& exts, const char* name) {
  return std::any_of(exts.begin(), exts.end(), [&](const XrExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

}  // namespace

struct XrDisplay::Handles {
  XrInstance instance = XR_NULL_HANDLE;
  XrSystemId system = XR_NULL_SYSTEM_ID;
  XrSession session = XR_NULL_HANDLE;
  XrSpace reference = XR_NULL_HANDLE;
  XrSpace view = XR_NULL_HANDLE;
  XrSwapchain swapchain = XR_NULL_HANDLE;
  std::vector<XrSwapchainImageOpenGLKHR> images;
  std::vector<GLuint> fbos;
  std::uint32_t image_index = 0;
  XrSwapchain hud_swapchain = XR_NULL_HANDLE;
  std::vector<XrSwapchainImageOpenGLKHR> hud_images;
  std::vector<GLuint> hud_fbos;
  std::uint32_t hud_index = 0;
  XrTime frame_display_time = 0;  // of the frame between xrBeginFrame and xrEndFrame
  PFN_xrConvertTimespecTimeToTimeKHR to_xr_time = nullptr;
  PFN_xrConvertTimeToTimespecTimeKHR from_xr_time = nullptr;
  std::atomic<XrPhase> phase{XrPhase::kIdle};  // for locateHead on other threads

  XrTime toXr(core::TimestampNs t_ns) const {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t_ns / core::kNsPerS);
    ts.tv_nsec = static_cast<long>(t_ns % core::kNsPerS);
    XrTime t = 0;
    to_xr_time(instance, &ts, &t);
    return t;
  }
  core::TimestampNs fromXr(XrTime t) const {
    timespec ts{};
    if (XR_FAILED(from_xr_time(instance, t, &ts))) return 0;
    return static_cast<core::TimestampNs>(ts.tv_sec) * core::kNsPerS + ts.tv_nsec;
  }
};

XrDisplay::XrDisplay() : xr_(std::make_unique<Handles>()) {}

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

namespace {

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

template <class Fn>
core::Status instanceProc(XrInstance instance, const char* name, Fn& fn) {
  PFN_xrVoidFunction f = nullptr;
  if (auto st = instanceProc(instance, name, f); !st) return st;
  fn = reinterpret_cast<Fn>(f);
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

// The camera image is sRGB-encoded: an sRGB swapchain takes its bytes as they are.
core::Result<std::int64_t> swapchainFormat(XrSession session) {
  std::uint32_t n_formats = 0;
  xrEnumerateSwapchainFormats(session, 0, &n_formats, nullptr);
  std::vector<std::int64_t> formats(n_formats);
  xrEnumerateSwapchainFormats(session, n_formats, &n_formats, formats.data());
  for (std::int64_t want : {std::int64_t{GL_SRGB8_ALPHA8}, std::int64_t{GL_RGBA8}}) {
    if (std::find(formats.begin(), formats.end(), want) != formats.end()) return want;
  }
  return core::Error{"OpenXR runtime offers neither GL_SRGB8_ALPHA8 nor GL_RGBA8"};
}

// One swapchain and a framebuffer for each of its images.
core::Status makeSwapchain(XrSession session, std::int64_t format, int w, int hgt, const char* what,
                           const XrGlContext& gl, XrSwapchain& chain,
                           std::vector<XrSwapchainImageOpenGLKHR>& images,
                           std::vector<GLuint>& fbos) {
  auto swci = xrStruct<XrSwapchainCreateInfo>(XR_TYPE_SWAPCHAIN_CREATE_INFO);
  swci.usageFlags = XR_SWAPCHAIN_USAGE_COLOR_ATTACHMENT_BIT | XR_SWAPCHAIN_USAGE_SAMPLED_BIT;
  swci.format = format;
  swci.sampleCount = 1;
  swci.width = static_cast<std::uint32_t>(w);
  swci.height = static_cast<std::uint32_t>(hgt);
  swci.faceCount = 1;
  swci.arraySize = 1;
  swci.mipCount = 1;
  if (XrResult r = xrCreateSwapchain(session, &swci, &chain); XR_FAILED(r))
    return core::Error{xrCallError((std::string("xrCreateSwapchain(") + what + ")").c_str(), r)};
  std::uint32_t n_images = 0;
  xrEnumerateSwapchainImages(chain, 0, &n_images, nullptr);
  images.assign(n_images, {XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR, nullptr, 0});
  if (XrResult r = xrEnumerateSwapchainImages(
          chain, n_images, &n_images, reinterpret_cast<XrSwapchainImageBaseHeader*>(images.data()));
      XR_FAILED(r))
    return core::Error{xrCallError("xrEnumerateSwapchainImages", r)};
  gl.make_current();
  fbos.assign(n_images, 0);
  glGenFramebuffers(static_cast<GLsizei>(n_images), fbos.data());
  for (std::uint32_t i = 0; i < n_images; ++i) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbos[i]);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, images[i].image, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return core::Error{std::string("OpenXR ") + what + " swapchain image " + std::to_string(i) +
                         " is not a complete GL framebuffer"};
  }
  return {};
}

}  // namespace

core::Result<std::unique_ptr<XrDisplay>> XrDisplay::create(const XrDisplayOptions& options,
                                                           const XrGlContext& gl) {
  const bool egl = gl.api == XrGlContext::Api::kEgl;
  if (!(options.resolution_scale > 0.05 && options.resolution_scale <= 4.0))
    return core::Error{"openxr: resolution scale must be in (0.05, 4]"};
  auto wanted = requiredExtensions(egl);
  if (!wanted) return wanted.error();

  std::unique_ptr<XrDisplay> d(new XrDisplay());  // private constructor
  Handles& h = *d->xr_;
  if (auto st = createInstance(options, *wanted, h.instance, h.system, d->description_); !st)
    return st.error();
  for (auto st : {instanceProc(h.instance, "xrConvertTimespecTimeToTimeKHR", h.to_xr_time),
                  instanceProc(h.instance, "xrConvertTimeToTimespecTimeKHR", h.from_xr_time)}) {
    if (!st) return st.error();
  }
  if (auto st = checkGlRequirements(h.instance, h.system); !st) return st.error();
  if (auto st = createSession(h.instance, h.system, gl, h.session); !st) return st.error();
  if (auto st = createSpaces(h.session, options.reference_space, h.reference, h.view); !st)
    return st.error();
  if (auto st =
          eyeImageSize(h.instance, h.system, options.resolution_scale, d->eye_w_px_, d->eye_h_px_);
      !st)
    return st.error();
  auto format = swapchainFormat(h.session);
  if (!format) return format.error();
  if (auto st = makeSwapchain(h.session, *format, 2 * d->eye_w_px_, d->eye_h_px_, "eyes", gl,
                              h.swapchain, h.images, h.fbos);
      !st)
    return st.error();
  if (options.hud_width_px > 0 && options.hud_height_px > 0) {
    if (auto st = makeSwapchain(h.session, *format, options.hud_width_px, options.hud_height_px,
                                "HUD", gl, h.hud_swapchain, h.hud_images, h.hud_fbos);
        !st)
      return st.error();
    d->hud_w_px_ = options.hud_width_px;
    d->hud_h_px_ = options.hud_height_px;
    d->hud_quad_ = options.hud_quad;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  spdlog::info("openxr: {}; OpenGL on {}, swapchain {}x{} ({} images, {}), {} space{}",
               d->description_, egl ? "EGL" : "a GLX window", 2 * d->eye_w_px_, d->eye_h_px_,
               h.images.size(), *format == GL_SRGB8_ALPHA8 ? "sRGB" : "RGBA8",
               core::enumName(kOpenXrSpaceNames, options.reference_space),
               d->hud_w_px_ > 0 ? ", HUD quad " + std::to_string(d->hud_w_px_) + "x" +
                                      std::to_string(d->hud_h_px_)
                                : std::string());
  return d;
}

XrDisplay::~XrDisplay() {
  Handles& h = *xr_;
  if (h.session != XR_NULL_HANDLE && running_) {
    // Tidy end: ask, keep the frame loop turning until STOPPING, end the session.
    requestExit();
    const core::TimestampNs give_up_ns = core::Clock::nowNs() + core::kNsPerS;
    while (running_ && core::Clock::nowNs() < give_up_ns) {
      if (!pollEvents() || !running_) break;
      XrFrame f;
      core::TimestampNs submit_ns = 0;
      if (!beginFrame(f)) break;
      f.should_render = false;  // no layer (endFrame releases an acquired image)
      if (!endFrame(f, f.eyes, submit_ns)) break;
    }
    if (running_) xrEndSession(h.session);
    running_ = false;
  }
  h.phase = XrPhase::kIdle;
  if (!h.fbos.empty()) glDeleteFramebuffers(static_cast<GLsizei>(h.fbos.size()), h.fbos.data());
  if (!h.hud_fbos.empty())
    glDeleteFramebuffers(static_cast<GLsizei>(h.hud_fbos.size()), h.hud_fbos.data());
  if (h.hud_swapchain != XR_NULL_HANDLE) xrDestroySwapchain(h.hud_swapchain);
  if (h.swapchain != XR_NULL_HANDLE) xrDestroySwapchain(h.swapchain);
  if (h.view != XR_NULL_HANDLE) xrDestroySpace(h.view);
  if (h.reference != XR_NULL_HANDLE) xrDestroySpace(h.reference);
  if (h.session != XR_NULL_HANDLE) xrDestroySession(h.session);
  if (h.instance != XR_NULL_HANDLE) xrDestroyInstance(h.instance);
}

core::Status XrDisplay::handleStateChange(int state) {
  Handles& h = *xr_;
  const XrPhase p = phaseOf(static_cast<XrSessionState>(state));
  spdlog::info("openxr: session {}", xrPhaseName(p));
  phase_ = p;
  h.phase = p;
  if (p >= XrPhase::kReady && p <= XrPhase::kFocused && p > furthest_) furthest_ = p;
  switch (p) {
    case XrPhase::kReady: {
      auto bi = xrStruct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
      bi.primaryViewConfigurationType = kViewType;
      if (XrResult r = xrBeginSession(h.session, &bi); XR_FAILED(r))
        return core::Error{xrCallError("xrBeginSession", r)};
      running_ = true;
      return {};
    }
    case XrPhase::kStopping:
      if (running_) xrEndSession(h.session);
      running_ = false;
      return {};
    case XrPhase::kExiting:
      exit_requested_ = true;
      return {};
    case XrPhase::kLossPending:
      running_ = false;  // the session is gone: no more frames, the caller tears down
      return core::Error{"OpenXR session lost (LOSS_PENDING): the runtime or headset went away"};
    default:
      return {};
  }
}

core::Status XrDisplay::pollEvents() {
  Handles& h = *xr_;
  for (;;) {
    auto ev = xrStruct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
    const XrResult r = xrPollEvent(h.instance, &ev);
    if (r == XR_EVENT_UNAVAILABLE) return {};
    if (XR_FAILED(r)) return core::Error{xrCallError("xrPollEvent", r)};
    switch (ev.type) {
      case XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED: {
        const auto& e = *reinterpret_cast<const XrEventDataSessionStateChanged*>(&ev);
        if (auto st = handleStateChange(e.state); !st) return st;
        break;
      }
      case XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING:
        running_ = false;
        h.phase = XrPhase::kLossPending;
        phase_ = XrPhase::kLossPending;
        return core::Error{"OpenXR instance loss pending: the runtime is going away"};
      default:
        break;  // events lost, space changes, interaction profiles: nothing to do
    }
  }
}

void XrDisplay::requestExit() {
  if (!running_ || exit_requested_) return;
  if (XrResult r = xrRequestExitSession(xr_->session); XR_FAILED(r))
    spdlog::warn("{}", xrCallError("xrRequestExitSession", r));
}

core::Status XrDisplay::beginFrame(XrFrame& frame) {
  Handles& h = *xr_;
  frame = XrFrame{};
  auto wi = xrStruct<XrFrameWaitInfo>(XR_TYPE_FRAME_WAIT_INFO);
  auto fs = xrStruct<XrFrameState>(XR_TYPE_FRAME_STATE);
  if (XrResult r = xrWaitFrame(h.session, &wi, &fs); XR_FAILED(r))
    return core::Error{xrCallError("xrWaitFrame", r)};
  auto bi = xrStruct<XrFrameBeginInfo>(XR_TYPE_FRAME_BEGIN_INFO);
  if (XrResult r = xrBeginFrame(h.session, &bi); XR_FAILED(r))
    return core::Error{xrCallError("xrBeginFrame", r)};
  ++counts_.frames_begun;
  frame.predicted_display_ns = h.fromXr(fs.predictedDisplayTime);
  frame.predicted_period_ns = static_cast<core::DurationNs>(fs.predictedDisplayPeriod);
  frame.should_render = fs.shouldRender == XR_TRUE;
  h.frame_display_time = fs.predictedDisplayTime;
  if (!frame.should_render) return {};

  auto vli = xrStruct<XrViewLocateInfo>(XR_TYPE_VIEW_LOCATE_INFO);
  vli.viewConfigurationType = kViewType;
  vli.displayTime = fs.predictedDisplayTime;
  vli.space = h.reference;
  auto vs = xrStruct<XrViewState>(XR_TYPE_VIEW_STATE);
  std::array<XrView, 2> views{};
  for (auto& v : views) v.type = XR_TYPE_VIEW;
  std::uint32_t n = 0;
  if (XrResult r = xrLocateViews(h.session, &vli, &vs, 2, &n, views.data()); XR_FAILED(r))
    return core::Error{xrCallError("xrLocateViews", r)};
  const bool orientation_ok = (vs.viewStateFlags & XR_VIEW_STATE_ORIENTATION_VALID_BIT) != 0;
  const bool position_ok = (vs.viewStateFlags & XR_VIEW_STATE_POSITION_VALID_BIT) != 0;
  frame.views_valid = orientation_ok && n == 2;
  if (frame.views_valid) ++counts_.views_located;
  for (std::size_t e = 0; e < 2; ++e) {
    frame.eyes[e].pose = poseFromXr(views[e].pose, frame.predicted_display_ns, position_ok);
    frame.eyes[e].angle_left_rad = views[e].fov.angleLeft;
    frame.eyes[e].angle_right_rad = views[e].fov.angleRight;
    frame.eyes[e].angle_up_rad = views[e].fov.angleUp;
    frame.eyes[e].angle_down_rad = views[e].fov.angleDown;
  }
  auto loc = xrStruct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  if (XR_SUCCEEDED(xrLocateSpace(h.view, h.reference, fs.predictedDisplayTime, &loc)) &&
      (loc.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT)) {
    frame.head = poseFromXr(loc.pose, frame.predicted_display_ns,
                            (loc.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0);
  }

  auto ai = xrStruct<XrSwapchainImageAcquireInfo>(XR_TYPE_SWAPCHAIN_IMAGE_ACQUIRE_INFO);
  if (XrResult r = xrAcquireSwapchainImage(h.swapchain, &ai, &h.image_index); XR_FAILED(r))
    return core::Error{xrCallError("xrAcquireSwapchainImage", r)};
  image_acquired_ = true;
  auto wait = xrStruct<XrSwapchainImageWaitInfo>(XR_TYPE_SWAPCHAIN_IMAGE_WAIT_INFO);
  wait.timeout = core::kNsPerS;
  if (XrResult r = xrWaitSwapchainImage(h.swapchain, &wait);
      XR_FAILED(r) || r == XR_TIMEOUT_EXPIRED)
    return core::Error{xrCallError("xrWaitSwapchainImage", r)};
  glBindFramebuffer(GL_FRAMEBUFFER, h.fbos[h.image_index]);
  glViewport(0, 0, 2 * eye_w_px_, eye_h_px_);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  return {};
}

namespace {

// A w x h block of `fbo` from (x0, 0), flipped to row 0 at the top.
void readBack(GLuint fbo, int x0, int w, int hgt, std::vector<std::uint8_t>& rows, RgbImage& out) {
  rows.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(hgt) * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x0, 0, w, hgt, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
  out.resize(w, hgt);
  for (int y = 0; y < hgt; ++y) {
    const std::uint8_t* src = rows.data() + static_cast<std::size_t>(hgt - 1 - y) * w * 4;
    for (int x = 0; x < w; ++x) std::memcpy(out.at(x, y), src + x * 4, 3);
  }
}

}  // namespace

void XrDisplay::readBackEye(int eye, RgbImage& out) {
  if (!image_acquired_) return;
  readBack(xr_->fbos[xr_->image_index], eye * eye_w_px_, eye_w_px_, eye_h_px_, rows_, out);
}

void XrDisplay::mirrorTo(int width_px, int height_px) {
  if (!image_acquired_) return;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, xr_->fbos[xr_->image_index]);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, 2 * eye_w_px_, eye_h_px_, 0, 0, width_px, height_px, GL_COLOR_BUFFER_BIT,
                    GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, xr_->fbos[xr_->image_index]);
}

core::Status XrDisplay::beginHud() {
  Handles& h = *xr_;
  if (!hasHud() || hud_acquired_) return core::Error{"openxr: no HUD swapchain, or it is acquired"};
  auto ai = xrStruct<XrSwapchainImageAcquireInfo>(XR_TYPE_SWAPCHAIN_IMAGE_ACQUIRE_INFO);
  if (XrResult r = xrAcquireSwapchainImage(h.hud_swapchain, &ai, &h.hud_index); XR_FAILED(r))
    return core::Error{xrCallError("xrAcquireSwapchainImage(HUD)", r)};
  hud_acquired_ = true;
  auto wait = xrStruct<XrSwapchainImageWaitInfo>(XR_TYPE_SWAPCHAIN_IMAGE_WAIT_INFO);
  wait.timeout = core::kNsPerS;
  if (XrResult r = xrWaitSwapchainImage(h.hud_swapchain, &wait);
      XR_FAILED(r) || r == XR_TIMEOUT_EXPIRED)
    return core::Error{xrCallError("xrWaitSwapchainImage(HUD)", r)};
  glBindFramebuffer(GL_FRAMEBUFFER, h.hud_fbos[h.hud_index]);
  glViewport(0, 0, hud_w_px_, hud_h_px_);
  return {};
}

void XrDisplay::readBackHud(RgbImage& out) {
  if (!hud_acquired_) return;
  readBack(xr_->hud_fbos[xr_->hud_index], 0, hud_w_px_, hud_h_px_, rows_, out);
}

core::Status XrDisplay::endHud() {
  Handles& h = *xr_;
  if (!hud_acquired_) return {};
  hud_acquired_ = false;
  auto ri = xrStruct<XrSwapchainImageReleaseInfo>(XR_TYPE_SWAPCHAIN_IMAGE_RELEASE_INFO);
  if (XrResult r = xrReleaseSwapchainImage(h.hud_swapchain, &ri); XR_FAILED(r))
    return core::Error{xrCallError("xrReleaseSwapchainImage(HUD)", r)};
  hud_released_ = true;
  // Back to the eyes' image if the frame has one.
  glBindFramebuffer(GL_FRAMEBUFFER, image_acquired_ ? h.fbos[h.image_index] : 0);
  glViewport(0, 0, 2 * eye_w_px_, eye_h_px_);
  return {};
}

core::Status XrDisplay::endFrame(const XrFrame& frame, const std::array<XrEyeView, 2>& layer_eyes,
                                 core::TimestampNs& submit_ns) {
  Handles& h = *xr_;
  if (image_acquired_) {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    auto ri = xrStruct<XrSwapchainImageReleaseInfo>(XR_TYPE_SWAPCHAIN_IMAGE_RELEASE_INFO);
    image_acquired_ = false;
    if (XrResult r = xrReleaseSwapchainImage(h.swapchain, &ri); XR_FAILED(r))
      return core::Error{xrCallError("xrReleaseSwapchainImage", r)};
  }
  if (hud_acquired_) {
    if (auto st = endHud(); !st) return st;
  }
  std::array<XrCompositionLayerProjectionView, 2> pv{};
  auto layer = xrStruct<XrCompositionLayerProjection>(XR_TYPE_COMPOSITION_LAYER_PROJECTION);
  auto hud = xrStruct<XrCompositionLayerQuad>(XR_TYPE_COMPOSITION_LAYER_QUAD);
  const XrCompositionLayerBaseHeader* layers[] = {
      reinterpret_cast<const XrCompositionLayerBaseHeader*>(&layer),
      reinterpret_cast<const XrCompositionLayerBaseHeader*>(&hud)};
  const bool with_layer = frame.should_render && frame.views_valid;
  const bool with_hud = with_layer && hud_released_;
  if (with_hud) {
    // Over the eyes' layer, fixed to the head; its alpha is the panel's translucency.
    hud.layerFlags = XR_COMPOSITION_LAYER_BLEND_TEXTURE_SOURCE_ALPHA_BIT |
                     XR_COMPOSITION_LAYER_UNPREMULTIPLIED_ALPHA_BIT;
    hud.space = h.view;
    hud.eyeVisibility = XR_EYE_VISIBILITY_BOTH;
    hud.subImage.swapchain = h.hud_swapchain;
    hud.subImage.imageRect = {{0, 0}, {hud_w_px_, hud_h_px_}};
    hud.pose = poseToXr(hud_quad_.pose_in_view);
    hud.size = {static_cast<float>(hud_quad_.width_m), static_cast<float>(hud_quad_.height_m)};
  }
  if (with_layer) {
    for (std::size_t e = 0; e < 2; ++e) {
      pv[e].type = XR_TYPE_COMPOSITION_LAYER_PROJECTION_VIEW;
      pv[e].pose = poseToXr(layer_eyes[e].pose);
      pv[e].fov = {static_cast<float>(layer_eyes[e].angle_left_rad),
                   static_cast<float>(layer_eyes[e].angle_right_rad),
                   static_cast<float>(layer_eyes[e].angle_up_rad),
                   static_cast<float>(layer_eyes[e].angle_down_rad)};
      pv[e].subImage.swapchain = h.swapchain;
      pv[e].subImage.imageRect = {{static_cast<std::int32_t>(e) * eye_w_px_, 0},
                                  {eye_w_px_, eye_h_px_}};
      pv[e].subImage.imageArrayIndex = 0;
    }
    layer.space = h.reference;
    layer.viewCount = 2;
    layer.views = pv.data();
  }
  auto ei = xrStruct<XrFrameEndInfo>(XR_TYPE_FRAME_END_INFO);
  ei.displayTime = h.frame_display_time;
  ei.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
  ei.layerCount = with_layer ? (with_hud ? 2 : 1) : 0;
  ei.layers = with_layer ? layers : nullptr;
  const XrResult r = xrEndFrame(h.session, &ei);
  submit_ns = core::Clock::nowNs();
  if (XR_FAILED(r)) return core::Error{xrCallError("xrEndFrame", r)};
  ++counts_.frames_submitted;
  if (with_layer) ++counts_.frames_rendered;
  if (with_hud) ++counts_.hud_layers;
  return {};
}

std::optional<core::Pose> XrDisplay::locateHead(core::TimestampNs t_ns) const {
  const Handles& h = *xr_;
  const XrPhase p = h.phase.load();
  if (p != XrPhase::kVisible && p != XrPhase::kFocused) return std::nullopt;
  auto loc = xrStruct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
  if (XR_FAILED(xrLocateSpace(h.view, h.reference, h.toXr(t_ns), &loc))) return std::nullopt;
  if (!(loc.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT)) return std::nullopt;
  return poseFromXr(loc.pose, t_ns,
                    (loc.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0);
}

}  // namespace periscope::renderer
