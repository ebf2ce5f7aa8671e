// renderer/openxr/xr_handles.h — what every file of the OpenXR display shares: the display's
// OpenXR handles (XrDisplay::Handles: instance, session, spaces, swapchains, time conversion),
// the zeroed-and-tagged struct helper, the view configuration, and the conversions between
// OpenXR's types and Periscope's.
//
//   xr_session.cpp     create, the session life-cycle (events, states, tidy end)
//   xr_instance.cpp    instance, system, GL requirements, session, spaces, eye image size
//   xr_swapchain.cpp   swapchain format, swapchains with their framebuffers, read-back
//   xr_frame_loop.cpp  wait/begin, views, end with the layers, mirror, head pose at a time
//   xr_hud_layer.cpp   the HUD panel's swapchain image: acquire, read back, release
//   xr_actions.cpp     hold-to-run's controller enable: action set, bindings, attach, reading
//   xr_gl_binding.cpp  the GL context a session binds to (EGL or a GLX window)
//   xr_convert.cpp     session states and poses between OpenXR and Periscope
//   xr_result.cpp      OpenXR results as one-line reasons
#pragma once

#include <atomic>
#include <cstdint>
#include <ctime>
#include <mutex>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/pose.h"
#include "renderer/openxr/xr_platform.h"
// After the platform header: it defines what openxr.h's platform parts need.
#include "renderer/openxr/xr_actions.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

// An OpenXR input/output struct: zeroed, with its type tag.
template <class T>
T xrStruct(XrStructureType type) {
  T s{};
  s.type = type;
  return s;
}

inline constexpr XrViewConfigurationType kViewType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;

// OpenXR's session state as the display's phase (IDLE and unknown states: kIdle).
XrPhase phaseOf(XrSessionState s);
// An OpenXR pose (metres) as a core::Pose (mm) stamped `t_ns`; the position only if valid.
core::Pose poseFromXr(const XrPosef& p, core::TimestampNs t_ns, bool position_valid);
// And back: a core::Pose (mm) as an OpenXR pose (metres).
XrPosef poseToXr(const core::Pose& p);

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
  XrEnableActions enable;                      // fixed after create (set null: none)
  std::mutex enable_mutex;                     // readEnable's sync-and-read, and enable_binding
  std::string enable_binding;  // enableBinding(): the profiles, or why there are none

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

}  // namespace periscope::renderer
