// renderer/openxr/xr_frame_loop.cpp — one OpenXR frame: wait and begin, locate the eyes and the
// head, acquire the eyes' image; end with the projection layer (and the HUD quad); the eyes'
// image read back or mirrored; the head located at any time.
#include <array>

#include "renderer/openxr/xr_handles.h"
#include "renderer/openxr/xr_result.h"
#include "renderer/openxr/xr_swapchain.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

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
