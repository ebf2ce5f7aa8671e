// renderer/openxr/xr_session.cpp — an OpenXR display's creation and its session life-cycle:
// events, state changes, the tidy end. The frame loop is xr_frame_loop.cpp, the HUD panel
// xr_hud_layer.cpp (the file map: xr_handles.h).
#include <spdlog/spdlog.h>

#include <string>

#include "renderer/openxr/xr_handles.h"
#include "renderer/openxr/xr_instance.h"
#include "renderer/openxr/xr_result.h"
#include "renderer/openxr/xr_swapchain.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

XrDisplay::XrDisplay() : xr_(std::make_unique<Handles>()) {}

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
  d->makeEnableActions();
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
  destroyEnableActions(h.enable);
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
      case XR_TYPE_EVENT_DATA_INTERACTION_PROFILE_CHANGED:
        updateEnableBinding();
        break;
      case XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING:
        running_ = false;
        h.phase = XrPhase::kLossPending;
        phase_ = XrPhase::kLossPending;
        return core::Error{"OpenXR instance loss pending: the runtime is going away"};
      default:
        break;  // events lost, space changes: nothing to do
    }
  }
}

void XrDisplay::requestExit() {
  if (!running_ || exit_requested_) return;
  if (XrResult r = xrRequestExitSession(xr_->session); XR_FAILED(r))
    spdlog::warn("{}", xrCallError("xrRequestExitSession", r));
}

}  // namespace periscope::renderer
