// renderer/openxr/xr_target.cpp — an OpenXR session as the display loop's target: wait, locate,
// draw both eyes into the side-by-side swapchain, the HUD panel, submit.
#include "renderer/xr_target.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <optional>
#include <string>
#include <utility>

#include "renderer/distortion_map.h"
#include "renderer/hud_panel.h"
#include "renderer/lens_model.h"
#include "renderer/xr_display.h"
#include "renderer/xr_eye_mapping.h"
#include "renderer/xr_graphics.h"

namespace periscope::renderer {
namespace {

bool visiblePhase(XrPhase p) {
  return p == XrPhase::kVisible || p == XrPhase::kFocused;
}

bool sameFov(const XrEyeView& a, const XrEyeView& b) {
  return a.angle_left_rad == b.angle_left_rad && a.angle_right_rad == b.angle_right_rad &&
         a.angle_up_rad == b.angle_up_rad && a.angle_down_rad == b.angle_down_rad;
}

XrDisplayOptions xrDisplayOptions(const XrTargetOptions& o) {
  XrDisplayOptions xo;
  xo.reference_space = o.display.openxr_space;
  xo.resolution_scale = o.display.openxr_resolution_scale;
  if (o.hud) {
    xo.hud_width_px = kHudPanelWidthPx;
    xo.hud_height_px = kHudPanelHeightPx;
  }
  return xo;
}

// Both eyes side by side in one swapchain: the distortion pass with lens-free eye geometry,
// its lenses set from the first located views (XrTarget::updateLensViews).
core::Result<DistortionSetup> xrEyesSetup(const XrTargetOptions& o,
                                          const core::StereoCalibration& calibration,
                                          const XrDisplay& xr) {
  ViewOptions view;
  view.alignment_deg = o.renderer.alignment_deg;
  view.edge_fade_px = o.renderer.edge_fade_px;
  return makeDistortionSetup(withResolution(flatProfile(), 2 * xr.eyeWidthPx(), xr.eyeHeightPx()),
                             calibration, view);
}

class XrTarget final : public DisplayTarget {
 public:
  XrTarget(const XrTargetOptions& o, const core::StereoCalibration& calibration,
           std::unique_ptr<XrGraphics> graphics, std::unique_ptr<XrDisplay> xr,
           DistortionSetup setup, std::unique_ptr<HudPanel> hud)
      : options_(o),
        graphics_(std::move(graphics)),
        xr_(std::move(xr)),
        drawer_(std::move(setup), gpuRendererOptions(o.renderer), calibration),
        hud_(std::move(hud)) {}

  ~XrTarget() override {
    const XrFrameCounts& n = xr_->counts();
    spdlog::info(
        "openxr: furthest state {}, {} frames begun, {} submitted OK ({} with a layer, {} with "
        "the HUD quad, {} failed), {} with located views",
        xrPhaseName(xr_->furthestPhase()), n.frames_begun, n.frames_submitted, n.frames_rendered,
        n.hud_layers, submit_failures_, n.views_located);
  }

  // The session's events. Not showing: the headset asleep or taken off, the session stopping
  // or lost; the loop disengages the arm on the change.
  TargetEvents pollEvents() override {
    TargetEvents out;
    const auto st = xr_->pollEvents();
    out.showing = st && visiblePhase(xr_->phase());
    if (!out.showing) out.not_showing = st ? xrPhaseName(xr_->phase()) : st.error().message;
    if (!st) {
      out.state = TargetState::kEnd;
      out.failure = st.error();
    } else if (xr_->exitRequested() || mirror_closed_) {
      out.state = TargetState::kEnd;
    } else {
      out.state = xr_->running() ? TargetState::kFrame : TargetState::kWait;
    }
    return out;
  }

  core::Status beginFrame(TargetFrame& frame) override {
    xf_ = XrFrame{};
    if (auto st = xr_->beginFrame(xf_); !st) return st;
    frame = TargetFrame{};
    frame.begun_ns = core::Clock::nowNs();
    frame.should_render = xf_.should_render;
    frame.views_valid = xf_.views_valid;
    frame.predicted_display_ns = xf_.predicted_display_ns;  // the runtime's, not a guess
    frame.head = xf_.head;
    layer_eyes_ = xf_.eyes;
    return updateLensViews();
  }

  FrameDrawer& drawer() override { return drawer_; }
  bool canUpload() const override { return lens_views_.has_value(); }

  // The panel is redrawn only with new lines (the quad shows the newest released panel), and
  // only in a frame the runtime wants drawn.
  void setHud(std::span<const std::string_view> lines) override {
    if (!hud_ || !xf_.should_render) return;
    if (auto st = xr_->beginHud(); st) {
      hud_->draw(lines);
      if (options_.on_hud_readback) {
        xr_->readBackHud(hud_readback_);
        options_.on_hud_readback(hud_readback_);
      }
    } else {
      spdlog::error("{}", st.error().message);
    }
    if (auto st = xr_->endHud(); !st) spdlog::error("{}", st.error().message);
  }

  void drawEyes(const TargetFrame&, const Eigen::Matrix3d& delta_R) override {
    const bool capture_pose_layer = options_.display.openxr_layer == OpenXrLayer::kCapturePose;
    drawer_.draw(xrEyeRotations(xf_, delta_R, capture_pose_layer, layer_eyes_),
                 options_.renderer.alignment_deg);
  }

  bool endFrame(const TargetFrame&, FrameTiming& timing, RgbImage* readback) override {
    bool read_back = false;
    if (xf_.should_render) {
      if (readback) {
        xr_->readBackEye(0, *readback);
        read_back = true;
      }
      graphics_->copyToMirror(*xr_);
    }
    core::TimestampNs submit_ns = 0;
    timing.missed_vsync = false;
    if (auto st = xr_->endFrame(xf_, layer_eyes_, submit_ns); !st) {
      ++submit_failures_;
      timing.missed_vsync = true;
      if (st.error().message != last_submit_error_) spdlog::error("{}", st.error().message);
      last_submit_error_ = st.error().message;
    }
    timing.swap_ns = submit_ns;  // xrEndFrame returned: the frame is the runtime's
    if (graphics_->presentMirror()) mirror_closed_ = true;
    return read_back;
  }

  void waitForNextRefresh() override {}  // xrWaitFrame paces

  std::string statusLine() const override {
    return fmt::format(
        "OPENXR: {}, {} layer, display period {:.1f} ms, {} frames submitted",
        xrPhaseName(xr_->phase()),
        options_.display.openxr_layer == OpenXrLayer::kCapturePose ? "capture-pose" : "reprojected",
        core::nsToMs(xf_.predicted_period_ns), xr_->counts().frames_submitted);
  }
  core::DurationNs displayLatencyNs() const override { return 0; }
  unsigned long x11WindowId() const override { return graphics_->mirrorX11WindowId(); }
  std::string description() const override { return xr_->description(); }
  XrDisplay* xrDisplay() override { return xr_.get(); }

 private:
  // The eyes' lenses follow the runtime's field of view (it may change while running).
  core::Status updateLensViews() {
    if (!xf_.should_render || !xf_.views_valid) return {};
    if (lens_views_ && sameFov((*lens_views_)[0], xf_.eyes[0]) &&
        sameFov((*lens_views_)[1], xf_.eyes[1]))
      return {};
    for (std::size_t e = 0; e < 2; ++e) {
      drawer_.setup().eyes[e].lens = undistortedEyeLens(xf_.eyes[e], static_cast<int>(e),
                                                        xr_->eyeWidthPx(), xr_->eyeHeightPx());
    }
    lens_views_ = xf_.eyes;
    return drawer_.applySetup();
  }

  XrTargetOptions options_;
  std::unique_ptr<XrGraphics> graphics_;  // outlives the display: its context is the session's
  std::unique_ptr<XrDisplay> xr_;
  FrameDrawer drawer_;
  std::unique_ptr<HudPanel> hud_;
  XrFrame xf_;                                          // the frame begun
  std::array<XrEyeView, 2> layer_eyes_;                 // the views the layer says it shows
  std::optional<std::array<XrEyeView, 2>> lens_views_;  // the fov the lenses are for
  RgbImage hud_readback_;
  std::uint64_t submit_failures_ = 0;
  std::string last_submit_error_;
  bool mirror_closed_ = false;
};

}  // namespace

core::Result<std::unique_ptr<DisplayTarget>> openXrTarget(
    const XrTargetOptions& options, const core::StereoCalibration& calibration) {
  auto graphics =
      XrGraphics::open(options.display.openxr_graphics, options.display.window_width_px);
  if (!graphics) return graphics.error();
  auto xr = XrDisplay::create(xrDisplayOptions(options), (*graphics)->context());
  if (!xr) return xr.error();
  std::unique_ptr<HudPanel> hud;
  if ((*xr)->hasHud()) {
    auto made = HudPanel::create((*xr)->hudWidthPx(), (*xr)->hudHeightPx());
    if (!made) return made.error();
    hud = std::move(*made);
  }
  auto setup = xrEyesSetup(options, calibration, **xr);
  if (!setup) return setup.error();
  return std::unique_ptr<DisplayTarget>(
      std::make_unique<XrTarget>(options, calibration, std::move(*graphics), std::move(*xr),
                                 std::move(*setup), std::move(hud)));
}

}  // namespace periscope::renderer
