// renderer/openxr/xr_hud_layer.cpp — the HUD panel's swapchain image: acquire and bind it,
// read it back, release it for the quad layer endFrame submits.
#include "renderer/openxr/xr_handles.h"
#include "renderer/openxr/xr_result.h"
#include "renderer/openxr/xr_swapchain.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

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

}  // namespace periscope::renderer
