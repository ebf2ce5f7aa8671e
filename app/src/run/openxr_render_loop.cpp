// app/src/run/openxr_render_loop.cpp — one OpenXR frame per iteration: wait, locate, draw, submit.
#include "app/src/run/openxr_render_loop.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <functional>
#include <optional>
#include <string>

#include "app/src/run/enable_wiring.h"
#include "app/src/run/loop_summary.h"
#include "app/src/run/status_text.h"
#include "app/src/run/view_solver.h"
#include "core/stop_signal.h"
#include "renderer/distortion_map.h"
#include "renderer/frame_drawer.h"
#include "renderer/hud_panel.h"
#include "renderer/lens_model.h"
#include "renderer/xr_display.h"
#include "renderer/xr_eye_mapping.h"
#include "renderer/xr_graphics.h"
#include "teleop/frame_record.h"

namespace periscope::app::run {
namespace {

// The display's head for the "openxr" pose source (robotlink cannot see the renderer).
class XrHeadLocator final : public tracking::HeadLocator {
 public:
  explicit XrHeadLocator(const renderer::XrDisplay& display) : display_(display) {}
  std::optional<core::Pose> locateHead(core::TimestampNs t_ns) const override {
    return display_.locateHead(t_ns);
  }

 private:
  const renderer::XrDisplay& display_;
};

// Attached while the display lives; detached (waiting for a locate in progress) before it goes.
class SlotAttachment {
 public:
  SlotAttachment(std::shared_ptr<tracking::HeadLocatorSlot> slot, const tracking::HeadLocator& l)
      : slot_(std::move(slot)) {
    if (slot_) slot_->attach(&l);
  }
  ~SlotAttachment() {
    if (slot_) slot_->detach();
  }
  SlotAttachment(const SlotAttachment&) = delete;
  SlotAttachment& operator=(const SlotAttachment&) = delete;

 private:
  std::shared_ptr<tracking::HeadLocatorSlot> slot_;
};

// "controller enable: bound to left valve/index_controller, ..." (or why it is not).
std::string controllerEnableText(const renderer::XrDisplay& xr) {
  const std::string binding = xr.enableBinding();
  if (!xr.hasEnableAction()) return "controller enable " + binding;
  return binding.empty() ? "controller enable: no controller bound"
                         : "controller enable: bound to " + binding;
}

bool visiblePhase(renderer::XrPhase p) {
  return p == renderer::XrPhase::kVisible || p == renderer::XrPhase::kFocused;
}

bool sameFov(const renderer::XrEyeView& a, const renderer::XrEyeView& b) {
  return a.angle_left_rad == b.angle_left_rad && a.angle_right_rad == b.angle_right_rad &&
         a.angle_up_rad == b.angle_up_rad && a.angle_down_rad == b.angle_down_rad;
}

enum class XrStep { kFrame, kWait, kEnd };

// The display's controller enable as the enable-input thread reads it; none without an action
// set (the display warned why).
std::function<teleop::ControllerReading()> controllerEnableReader(const renderer::XrDisplay& xr) {
  if (!xr.hasEnableAction()) return {};
  return [&xr] {
    const renderer::XrEnableReading r = xr.readEnable();
    teleop::ControllerReading out{};
    for (std::size_t i = 0; i < out.size(); ++i) {
      out[i] = r.hands[i] == renderer::XrHandEnable::kPressed ? teleop::ControllerEnable::kPressed
               : r.hands[i] == renderer::XrHandEnable::kReleased
                   ? teleop::ControllerEnable::kReleased
                   : teleop::ControllerEnable::kUnavailable;
    }
    return out;
  };
}

// The HUD's OpenXR line; in hold-to-run it says what the controller enable is bound to.
std::string openXrLine(const renderer::XrDisplay& xr, const renderer::XrFrame& xf,
                       const teleop::RobotLoopStatus& rs) {
  std::string line =
      fmt::format("OPENXR: {}, display period {:.1f} ms, {} frames submitted",
                  renderer::xrPhaseName(xr.phase()), core::nsToMs(xf.predicted_period_ns),
                  xr.counts().frames_submitted);
  if (rs.enable_mode == teleop::EnableMode::kHoldToRun) line += "; " + controllerEnableText(xr);
  return line;
}

// The session's events, once per iteration. The operator no longer sees the camera (headset
// asleep or taken off, session stopping or lost): the arm disengages and holds whatever the head
// source does, and stays so until the operator engages again with the view back.
XrStep pollSession(renderer::XrDisplay& xr, LoopControl& control, bool& was_visible,
                   std::optional<core::Error>& failure) {
  const auto st = xr.pollEvents();
  const bool visible = st && visiblePhase(xr.phase());
  if (was_visible && !visible) {
    control.command(teleop::OperatorCommand::kDisengage);
    spdlog::warn("openxr: the headset no longer shows the view ({}): arm disengaged, robot holds",
                 st ? renderer::xrPhaseName(xr.phase()) : st.error().message);
  }
  was_visible = visible;
  if (!st) {
    failure = st.error();
    return XrStep::kEnd;
  }
  if (xr.exitRequested()) return XrStep::kEnd;
  return xr.running() ? XrStep::kFrame : XrStep::kWait;
}

renderer::XrDisplayOptions xrDisplayOptions(const AppConfig& cfg) {
  renderer::XrDisplayOptions xo;
  xo.reference_space = cfg.display.openxr_space;
  xo.resolution_scale = cfg.display.openxr_resolution_scale;
  if (cfg.run.hud) {
    xo.hud_width_px = renderer::kHudPanelWidthPx;
    xo.hud_height_px = renderer::kHudPanelHeightPx;
  }
  return xo;
}

// Both eyes side by side in one swapchain: the distortion pass with lens-free eye geometry,
// its lenses set from the first located views (updateLensViews).
core::Result<renderer::FrameDrawer> makeXrDrawer(const AppConfig& cfg,
                                                 const core::StereoCalibration& calibration,
                                                 const renderer::XrDisplay& xr) {
  renderer::ViewOptions view;
  view.alignment_deg = cfg.renderer.alignment_deg;
  view.edge_fade_px = cfg.renderer.edge_fade_px;
  auto setup = renderer::makeDistortionSetup(
      renderer::withResolution(renderer::flatProfile(), 2 * xr.eyeWidthPx(), xr.eyeHeightPx()),
      calibration, view);
  if (!setup) return setup.error();
  renderer::GpuRendererOptions ro;
  ro.shader_dir = cfg.renderer.shader_dir;
  ro.pbo_count = cfg.renderer.pbo_count;
  ro.lens_table = cfg.renderer.lens_table;
  ro.mesh_cell_px = cfg.renderer.mesh_cell_px;
  return renderer::FrameDrawer(std::move(*setup), ro, calibration);
}

// The eyes' lenses follow the runtime's field of view (it may change while running).
core::Status updateLensViews(renderer::FrameDrawer& drawer, const renderer::XrFrame& xf,
                             const renderer::XrDisplay& xr,
                             std::optional<std::array<renderer::XrEyeView, 2>>& lens_views) {
  if (!xf.should_render || !xf.views_valid) return {};
  if (lens_views && sameFov((*lens_views)[0], xf.eyes[0]) && sameFov((*lens_views)[1], xf.eyes[1]))
    return {};
  for (std::size_t e = 0; e < 2; ++e) {
    drawer.setup().eyes[e].lens = renderer::undistortedEyeLens(xf.eyes[e], static_cast<int>(e),
                                                               xr.eyeWidthPx(), xr.eyeHeightPx());
  }
  lens_views = xf.eyes;
  return drawer.applySetup();
}

// The headset HUD: status text on a panel the runtime composites as a quad layer over the eyes,
// redrawn at 5 Hz (the quad shows the newest panel).
void drawXrHud(renderer::XrDisplay& xr, renderer::HudPanel& hud, StatusText& text,
               const RenderLoopParts& p, const LoopControl& control, const ViewSolver& solver,
               const renderer::XrFrame& xf, const teleop::FrameRecord& rec, const RunHooks& hooks,
               renderer::RgbImage& hud_readback) {
  const core::TimestampNs now_ns = core::Clock::nowNs();
  if (!xf.should_render || !text.due(now_ns)) return;
  const teleop::RobotLoopStatus& rs = control.status_;
  const bool capture_pose_layer =
      p.config.display.openxr_layer == renderer::OpenXrLayer::kCapturePose;
  text.line(0) = robotLine(rs);
  text.line(1) = "ROBOT LINK: " + p.link.statusLine();
  text.line(2) = cameraLine(p.camera);
  text.line(3) = fmt::format("VIEW: {} layer, reprojection {}, correction {:.1f} deg",
                             capture_pose_layer ? "capture-pose" : "reprojected",
                             !control.reprojection_        ? "OFF"
                             : solver.capturePoseMissing() ? "on but NO CAMERA POSE at capture"
                                                           : "on",
                             rec.correction_deg);
  text.line(4) =
      latencyLine(xf.predicted_display_ns,
                  solver.haveFrame() ? std::optional(solver.frame().capture_ns) : std::nullopt,
                  rec.pose_sample_ns != 0 ? std::optional(rec.pose_sample_ns) : std::nullopt);
  text.line(5) = openXrLine(xr, xf, rs);
  text.line(6) = poseLine(p.robot_loop.poseSourceName(), rs, now_ns, std::nullopt);
  text.line(7) = "AUDIO: " + audioLine(p.audio);
  const std::string unsafe = unsafeLimitsLine(unlockedLimits(p.config));
  if (!unsafe.empty()) text.line(8) = unsafe;
  text.publish(unsafe.empty() ? 8 : 9);
  if (auto hst = xr.beginHud(); hst) {
    hud.draw(text.shown());
    if (hooks.on_hud_readback) {
      xr.readBackHud(hud_readback);
      hooks.on_hud_readback(hud_readback);
    }
  } else {
    spdlog::error("{}", hst.error().message);
  }
  if (auto hst = xr.endHud(); !hst) spdlog::error("{}", hst.error().message);
}

}  // namespace

core::Result<RunSummary> runOpenXrRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const AppConfig& cfg = p.config;
  const RunConfig& rc = cfg.run;
  auto graphics =
      renderer::XrGraphics::open(cfg.display.openxr_graphics, cfg.display.window_width_px);
  if (!graphics) return graphics.error();
  auto xr_made = renderer::XrDisplay::create(xrDisplayOptions(cfg), (*graphics)->context());
  if (!xr_made) return xr_made.error();
  renderer::XrDisplay& xr = **xr_made;
  std::unique_ptr<renderer::HudPanel> hud;
  if (xr.hasHud()) {
    auto made = renderer::HudPanel::create(xr.hudWidthPx(), xr.hudHeightPx());
    if (!made) return made.error();
    hud = std::move(*made);
  }
  const XrHeadLocator locator(xr);
  const SlotAttachment attachment(p.openxr_head, locator);  // detached before xr is destroyed
  const bool head_from_xr = cfg.pose.source == tracking::PoseSourceKind::kOpenXr;
  const bool capture_pose_layer = cfg.display.openxr_layer == renderer::OpenXrLayer::kCapturePose;
  auto drawer = makeXrDrawer(cfg, p.calibration, xr);
  if (!drawer) return drawer.error();
  std::optional<std::array<renderer::XrEyeView, 2>> lens_views;  // the fov the lenses are for
  ViewSolver solver(p);
  LoopControl control(p.robot_loop);
  control.reprojection_ = rc.reprojection;
  // Hold-to-run: the controller's enable action, polled at 1 kHz on the enable-input thread, and
  // the joystick (the headset has no X window for the E key). Declared after xr: destroyed, and
  // its polling stopped, before the display.
  auto enable_inputs = startEnableInputs(p.robot_loop.enableMode(), cfg.enable, rc, 0, p.robot_loop,
                                         controllerEnableReader(xr));
  if (!enable_inputs) return enable_inputs.error();
  StatusText status_text;
  RunStatsCollector stats;
  renderer::RgbImage readback, hud_readback;
  renderer::FrameTiming no_gpu_timing;
  std::uint64_t submit_failures = 0;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = rc.seconds > 0 ? start_ns + core::sToNs(rc.seconds) : 0;
  std::optional<core::Error> failure;
  std::string last_submit_error;
  bool was_visible = false;
  for (std::int64_t index = 0; !control.quit_ && !core::stopRequested() &&
                               (end_ns == 0 || core::Clock::nowNs() < end_ns);) {
    const XrStep step = pollSession(xr, control, was_visible, failure);
    if (step == XrStep::kEnd) break;
    if (step == XrStep::kWait) {
      // Not yet READY, or stopped (headset asleep): no frames; the pose source gives nothing
      // new, so the arm holds on its stale-input watchdog.
      core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
      continue;
    }
    p.robot_loop.takeStatus(control.status_);
    solver.takeHeadUpdates();
    renderer::XrFrame xf;
    if (auto bst = xr.beginFrame(xf); !bst) {
      control.command(teleop::OperatorCommand::kDisengage);
      spdlog::warn("openxr: no more frames: arm disengaged, robot holds");
      failure = bst.error();
      break;
    }
    const core::TimestampNs located_ns = core::Clock::nowNs();
    teleop::FrameRecord rec;
    rec.display_index = index;
    rec.hold = control.status_.hold;
    rec.reprojection = control.reprojection_;
    rec.predicted_display_ns = xf.predicted_display_ns;  // the runtime's, not a guess
    if (auto lst = updateLensViews(*drawer, xf, xr, lens_views); !lst) return lst.error();
    if (auto fst = solver.takeFrame(*drawer, lens_views.has_value()); !fst) return fst.error();
    const Eigen::Matrix3d delta_R =
        solver.xrView(rec, xf.predicted_display_ns, head_from_xr ? xf.head : std::nullopt,
                      located_ns, control.reprojection_);

    std::array<renderer::XrEyeView, 2> layer_eyes = xf.eyes;
    const bool drawn = xf.should_render && drawer->ready() && solver.haveFrame() && xf.views_valid;
    bool read_back = false;
    if (hud) drawXrHud(xr, *hud, status_text, p, control, solver, xf, rec, hooks, hud_readback);
    if (xf.should_render) {
      if (drawn) {
        drawer->draw(renderer::xrEyeRotations(xf, delta_R, capture_pose_layer, layer_eyes),
                     cfg.renderer.alignment_deg);
      }
      read_back =
          hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0;
      if (read_back) xr.readBackEye(0, readback);
      (*graphics)->copyToMirror(xr);
    }
    core::TimestampNs submit_ns = 0;
    if (auto est = xr.endFrame(xf, layer_eyes, submit_ns); !est) {
      ++submit_failures;
      rec.missed_vsync = true;
      if (est.error().message != last_submit_error) spdlog::error("{}", est.error().message);
      last_submit_error = est.error().message;
    }
    if ((*graphics)->presentMirror()) control.quit_ = true;
    drawer->pollGpuTiming();
    recordStageTimes(rec, drawn ? drawer->timing() : no_gpu_timing);
    rec.swap_ns = submit_ns;  // xrEndFrame returned: the frame is the runtime's
    if (p.frames_csv) p.frames_csv->pushRecord(rec);
    stats.add(rec, 0);
    if (read_back) hooks.on_readback(readback, rec);
    if (hooks.on_frame) hooks.on_frame(rec, control);
    ++index;
  }

  const renderer::XrFrameCounts& n = xr.counts();
  spdlog::info(
      "openxr: furthest state {}, {} frames begun, {} submitted OK ({} with a layer, {} with the "
      "HUD quad, {} failed), {} with located views",
      renderer::xrPhaseName(xr.furthestPhase()), n.frames_begun, n.frames_submitted,
      n.frames_rendered, n.hud_layers, submit_failures, n.views_located);
  if (failure) return *failure;
  RunSummary summary = summarizeRun(p, stats, start_ns, solver, control.status_);
  if (*enable_inputs) {
    const std::string inputs = enableInputsText(**enable_inputs, cfg.enable);
    summary.arm_status += "; enable inputs: " + (inputs.empty() ? "none" : inputs);
    if ((*enable_inputs)->readsController()) summary.arm_status += "; " + controllerEnableText(xr);
  }
  return summary;
}

}  // namespace periscope::app::run
