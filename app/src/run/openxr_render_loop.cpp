// app/src/run/openxr_render_loop.cpp — one OpenXR frame per iteration: wait, locate, draw, submit.
#include "app/src/run/openxr_render_loop.h"

#include <GL/glew.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <optional>

#include "app/src/run/frame_record.h"
#include "core/stop_signal.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/headless_context.h"
#include "renderer/hud_panel.h"
#include "renderer/lens_model.h"
#include "renderer/xr_display.h"
#include "renderer/xr_eye_mapping.h"
#include "renderer/window.h"
#include "tracking/head_mapping.h"
#include "tracking/pose_predictor.h"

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

bool visiblePhase(renderer::XrPhase p) {
  return p == renderer::XrPhase::kVisible || p == renderer::XrPhase::kFocused;
}

bool sameFov(const renderer::XrEyeView& a, const renderer::XrEyeView& b) {
  return a.angle_left_rad == b.angle_left_rad && a.angle_right_rad == b.angle_right_rad &&
         a.angle_up_rad == b.angle_up_rad && a.angle_down_rad == b.angle_down_rad;
}

}  // namespace

core::Result<RunSummary> runOpenXrRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const AppConfig& cfg = p.config;
  const RunConfig& rc = cfg.run;
  // The session's GL context: headless EGL, or a GLX window that mirrors both eyes.
  std::unique_ptr<renderer::HeadlessContext> headless;
  std::unique_ptr<renderer::Window> mirror;
  renderer::XrGlContext gl_context;
  if (cfg.display.openxr_graphics == renderer::OpenXrGraphics::kGlx) {
    renderer::WindowOptions wo;
    wo.width_px = cfg.display.window_width_px;
    wo.height_px = cfg.display.window_width_px / 2;  // both eyes side by side, square each
    wo.vsync = false;  // the runtime paces the frames (xrWaitFrame), not the desktop
    wo.title = "Periscope (OpenXR mirror)";
    auto w = renderer::Window::open(wo);
    if (!w)
      return core::Error{"openxr with display.openxr_graphics = \"glx\": " + w.error().message};
    mirror = std::move(*w);
    auto c = renderer::xrGlContext(*mirror);
    if (!c) return c.error();
    gl_context = *c;
  } else {
    auto gl = renderer::HeadlessContext::create();
    if (!gl) return gl.error();
    headless = std::move(*gl);
    headless->makeCurrent();
    gl_context = renderer::xrGlContext(*headless);
  }
  renderer::XrDisplayOptions xo;
  xo.reference_space = cfg.display.openxr_space;
  xo.resolution_scale = cfg.display.openxr_resolution_scale;
  if (rc.hud) {
    xo.hud_width_px = renderer::kHudPanelWidthPx;
    xo.hud_height_px = renderer::kHudPanelHeightPx;
  }
  auto xr_made = renderer::XrDisplay::create(xo, gl_context);
  if (!xr_made) return xr_made.error();
  renderer::XrDisplay& xr = **xr_made;
  // The HUD: status text on a panel the runtime composites as a quad layer over the eyes.
  std::unique_ptr<renderer::HudPanel> hud;
  if (xr.hasHud()) {
    auto made = renderer::HudPanel::create(xr.hudWidthPx(), xr.hudHeightPx());
    if (!made) return made.error();
    hud = std::move(*made);
  }
  std::array<std::string, 8> lines;
  std::array<std::string_view, 8> line_views;
  core::TimestampNs status_text_ns = 0;
  renderer::RgbImage hud_readback;
  const XrHeadLocator locator(xr);
  const SlotAttachment attachment(p.openxr_head, locator);  // detached before xr is destroyed
  const bool head_from_xr = cfg.pose.source == tracking::PoseSourceKind::kOpenXr;
  const bool capture_pose_layer = cfg.display.openxr_layer == renderer::OpenXrLayer::kCapturePose;
  const int eye_w = xr.eyeWidthPx(), eye_h = xr.eyeHeightPx();

  // Both eyes side by side in one swapchain: the distortion pass with lens-free eye geometry.
  renderer::ViewOptions view;
  view.alignment_deg = cfg.renderer.alignment_deg;
  view.edge_fade_px = cfg.renderer.edge_fade_px;
  auto setup = renderer::makeDistortionSetup(
      renderer::withResolution(renderer::flatProfile(), 2 * eye_w, eye_h), p.calibration, view);
  if (!setup) return setup.error();
  renderer::GpuRendererOptions ro;
  ro.shader_dir = cfg.renderer.shader_dir;
  ro.pbo_count = cfg.renderer.pbo_count;
  ro.lens_table = cfg.renderer.lens_table;
  ro.mesh_cell_px = cfg.renderer.mesh_cell_px;
  std::unique_ptr<renderer::DistortionRenderer> gpu;  // made once a frame and the views exist
  int gpu_w = 0, gpu_h = 0;
  core::PixelFormat gpu_format = core::PixelFormat::kBgr8;
  std::optional<std::array<renderer::XrEyeView, 2>> lens_views;  // the fov the lenses are for

  tracking::PosePredictor predictor(cfg.prediction);
  tracking::HeadToRobotMapping mapping = p.robot_loop.initialMapping();
  std::optional<core::Pose> newest_head;
  LoopControl control(p.robot_loop);
  control.reprojection_ = rc.reprojection;
  RunStatsCollector stats;
  core::StereoFrame frame;
  bool have_frame = false, frame_pending = false;
  std::uint64_t frames_shown = 0, submit_failures = 0;
  renderer::RgbImage readback;
  renderer::FrameTiming no_gpu_timing;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = rc.seconds > 0 ? start_ns + core::sToNs(rc.seconds) : 0;
  std::int64_t index = 0;
  std::optional<core::Error> failure;
  std::string last_submit_error;

  bool was_visible = false;
  while (!control.quit_ && !core::stopRequested() &&
         (end_ns == 0 || core::Clock::nowNs() < end_ns)) {
    const auto st = xr.pollEvents();
    // The operator no longer sees the camera (headset asleep or taken off, session stopping or
    // lost): the arm disengages and holds whatever the head source does, and stays so until the
    // operator engages again with the view back.
    const bool visible = st && visiblePhase(xr.phase());
    if (was_visible && !visible) {
      control.command(OperatorCommand::kDisengage);
      spdlog::warn("openxr: the headset no longer shows the view ({}): arm disengaged, robot holds",
                   st ? renderer::xrPhaseName(xr.phase()) : st.error().message);
    }
    was_visible = visible;
    if (!st) {
      failure = st.error();
      break;
    }
    if (xr.exitRequested()) break;
    if (!xr.running()) {
      // Not yet READY, or stopped (headset asleep): no frames; the pose source gives nothing
      // new, so the arm holds on its stale-input watchdog.
      core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
      continue;
    }
    p.robot_loop.takeStatus(control.status_);
    takeHeadUpdates(p, mapping, predictor, newest_head);

    renderer::XrFrame xf;
    if (auto bst = xr.beginFrame(xf); !bst) {
      control.command(OperatorCommand::kDisengage);
      spdlog::warn("openxr: no more frames: arm disengaged, robot holds");
      failure = bst.error();
      break;
    }
    const core::TimestampNs located_ns = core::Clock::nowNs();
    FrameRecord rec;
    rec.display_index = index;
    rec.hold = control.status_.hold;
    rec.reprojection = control.reprojection_;
    rec.predicted_display_ns = xf.predicted_display_ns;  // the runtime's, not a guess

    if (p.mailbox.takeNewest(frame)) frame_pending = true;
    if (xf.should_render && xf.views_valid &&
        (!lens_views || !sameFov((*lens_views)[0], xf.eyes[0]) ||
         !sameFov((*lens_views)[1], xf.eyes[1]))) {
      for (int e = 0; e < 2; ++e) {
        setup->eyes[static_cast<std::size_t>(e)].lens =
            renderer::undistortedEyeLens(xf.eyes[static_cast<std::size_t>(e)], e, eye_w, eye_h);
      }
      lens_views = xf.eyes;
      if (gpu) {
        if (auto st = gpu->setMapping(*setup); !st) return st.error();
      }
    }
    if (lens_views && (frame_pending || (have_frame && !gpu))) {
      if (!gpu || gpu_w != frame.width_px || gpu_h != frame.height_px ||
          gpu_format != frame.format) {
        setup->frame_w_px = frame.width_px;
        setup->frame_h_px = frame.height_px;
        auto made = renderer::DistortionRenderer::create(*setup, frame.format, ro);
        if (!made) return made.error();
        gpu = std::move(*made);
        gpu_w = frame.width_px;
        gpu_h = frame.height_px;
        gpu_format = frame.format;
      }
      if (auto st = gpu->upload(frame); st) {
        if (frame_pending) ++frames_shown;
        have_frame = true;
        frame_pending = false;
      } else {
        spdlog::error("frame upload: {}", st.error().message);
      }
    }

    // The head at the display time: the runtime's own prediction when it is the pose source
    // (it predicts to its display), else Periscope's predictor as on a monitor.
    Eigen::Matrix3d delta_R = Eigen::Matrix3d::Identity();
    std::optional<core::Pose> head;
    if (head_from_xr && xf.head) {
      head = *xf.head;
      rec.pose_sample_ns = located_ns;  // when the runtime's tracking was last read
    } else if (newest_head) {
      head = *newest_head;
      rec.pose_sample_ns = newest_head->time_ns;
      if (rc.prediction) {
        if (auto pred = predictor.predictAt(xf.predicted_display_ns)) {
          head->position_mm = pred->position_mm;
          head->orientation = pred->orientation;
        }
      }
    }
    if (have_frame) {
      const auto captured = recordShownFrame(rec, frame, p.camera_history);
      if (control.reprojection_ && captured && head && mapping.centred()) {
        const core::Pose desired = mapping.map(*head);
        delta_R = reprojectionRotation(desired.orientation, captured->orientation);
        rec.view = desired.orientation;
        rec.correction_deg = core::radToDeg(Eigen::AngleAxisd(delta_R).angle());
      }
    }

    std::array<renderer::XrEyeView, 2> layer_eyes = xf.eyes;
    renderer::FrameTiming* timing = &no_gpu_timing;
    bool read_back = false;
    const core::TimestampNs now_ns = core::Clock::nowNs();
    if (hud && xf.should_render && now_ns - status_text_ns >= 200 * core::kNsPerMs) {
      // Redrawn at 5 Hz (the operator cannot read faster); the quad shows the newest panel.
      status_text_ns = now_ns;
      const RobotLoopStatus& rs = control.status_;
      const capture::SourceStatus cs = p.camera.status();
      const auto ms = [](bool known, core::DurationNs ns) {
        return known ? fmt::format("{:.1f} ms", core::nsToMs(ns)) : std::string("n/a");
      };
      lines[0] = robotLine(rs);
      lines[1] = "ROBOT LINK: " + p.link.statusLine();
      lines[2] = fmt::format("CAMERA: {} {}{}", p.camera.name(), capture::sourceStateName(cs.state),
                             cs.reason.empty() ? "" : " (" + cs.reason + ")");
      lines[3] = fmt::format("VIEW: {} layer, reprojection {}, correction {:.1f} deg",
                             capture_pose_layer ? "capture-pose" : "reprojected",
                             control.reprojection_ ? "on" : "OFF", rec.correction_deg);
      lines[4] =
          fmt::format("LATENCY: glass-to-glass {}, motion-to-photon {}",
                      ms(have_frame, xf.predicted_display_ns - frame.capture_ns),
                      ms(rec.pose_sample_ns != 0, xf.predicted_display_ns - rec.pose_sample_ns));
      lines[5] = fmt::format("OPENXR: {}, display period {:.1f} ms, {} frames submitted",
                             renderer::xrPhaseName(xr.phase()),
                             core::nsToMs(xf.predicted_period_ns), xr.counts().frames_submitted);
      lines[6] =
          rs.head_samples == 0
              ? "POSE: " + p.robot_loop.poseSourceName() + ", no samples yet"
              : fmt::format("POSE: {}, last sample {:.0f} ms ago", p.robot_loop.poseSourceName(),
                            core::nsToMs(now_ns - rs.last_head_ns));
      lines[7] = "AUDIO: " + audioLine(p.audio);
      for (std::size_t i = 0; i < lines.size(); ++i) line_views[i] = lines[i];
      if (auto hst = xr.beginHud(); hst) {
        hud->draw(line_views);
        if (hooks.on_hud_readback) {
          xr.readBackHud(hud_readback);
          hooks.on_hud_readback(hud_readback);
        }
      } else {
        spdlog::error("{}", hst.error().message);
      }
      if (auto hst = xr.endHud(); !hst) spdlog::error("{}", hst.error().message);
    }
    if (xf.should_render) {
      glClearColor(0, 0, 0, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      if (gpu && have_frame && xf.views_valid) {
        std::array<Eigen::Matrix3d, 2> eye_delta;
        for (std::size_t e = 0; e < 2; ++e) {
          // Each eye's own turn from the head (canted displays), then the reprojection.
          const Eigen::Matrix3d R_head_eye =
              xf.head ? (xf.head->orientation.conjugate() * xf.eyes[e].pose.orientation)
                            .toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
          if (capture_pose_layer) {
            // Drawn as captured; the layer says where that view points, the runtime rotates.
            eye_delta[e] = renderer::opticalFromXr(R_head_eye);
            layer_eyes[e] = renderer::capturePoseView(xf.eyes[e], delta_R);
          } else {
            eye_delta[e] = delta_R * renderer::opticalFromXr(R_head_eye);
          }
        }
        gpu->setEyeRotations(
            renderer::composeEyeRotation(p.calibration.left, eye_delta[0], view.alignment_deg[0]),
            renderer::composeEyeRotation(p.calibration.right, eye_delta[1], view.alignment_deg[1]));
        gpu->draw();
        timing = &gpu->timing();
      }
      if (hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0) {
        xr.readBackEye(0, readback);
        read_back = true;
      }
      if (mirror) xr.mirrorTo(mirror->framebufferWidthPx(), mirror->framebufferHeightPx());
    }
    core::TimestampNs submit_ns = 0;
    if (auto est = xr.endFrame(xf, layer_eyes, submit_ns); !est) {
      ++submit_failures;
      rec.missed_vsync = true;
      if (est.error().message != last_submit_error) spdlog::error("{}", est.error().message);
      last_submit_error = est.error().message;
    }
    if (mirror) {
      // The desktop's copy: not vsync'd, so it never holds up the runtime's pacing.
      renderer::FrameTiming mirror_timing;
      mirror->swap(mirror_timing);
      if (mirror->pollClose()) control.quit_ = true;
    }
    if (gpu) gpu->pollGpuTiming();
    rec.upload_ms = timing->upload_ms;
    rec.draw_ms = timing->draw_ms;
    rec.gpu_ms = timing->gpu_ms;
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
  RunSummary summary;
  summary.frames = stats.frames();
  summary.seconds = core::nsToS(core::Clock::nowNs() - start_ns);
  summary.missed_vsyncs = stats.missedVsyncs();
  summary.camera_frames_shown = frames_shown;
  summary.targets_sent = control.status_.targets_sent;
  summary.stages = stats.distributions();
  return summary;
}

}  // namespace periscope::app::run
