// app/src/run/render_loop.cpp — one displayed frame per iteration on a window or headless
// surface, paced by vsync (or the emulated refresh when headless).
#include "app/src/run/render_loop.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <optional>
#include <string>

#include "app/src/run/enable_wiring.h"
#include "app/src/run/input_wiring.h"
#include "app/src/run/loop_summary.h"
#include "app/src/run/openxr_render_loop.h"
#include "app/src/run/status_text.h"
#include "app/src/run/view_solver.h"
#include "core/stop_signal.h"
#include "renderer/display_clock.h"
#include "renderer/distortion_map.h"
#include "renderer/frame_drawer.h"
#include "renderer/hud.h"
#include "renderer/lens_model.h"
#include "renderer/lens_tuning.h"
#include "renderer/renderer_config.h"
#include "renderer/surface.h"
#include "teleop/frame_record.h"

namespace periscope::app::run {
namespace {

renderer::GpuRendererOptions gpuOptions(const renderer::RendererConfig& r) {
  renderer::GpuRendererOptions ro;
  ro.shader_dir = r.shader_dir;
  ro.pbo_count = r.pbo_count;
  ro.lens_table = r.lens_table;
  ro.mesh_cell_px = r.mesh_cell_px;
  return ro;
}

// The draw on a window or headless surface: the headset profile at the surface's size, its
// distortion pass, and (windows only) the HUD with live lens tuning.
struct MonitorView {
  renderer::HmdProfile display_profile;
  renderer::ViewOptions view;
  std::array<double, 2> alignment_deg{};
  std::array<Eigen::Vector2d, 2> lens_centres_px;
  std::optional<renderer::FrameDrawer> drawer;
  std::unique_ptr<renderer::Hud> hud;  // null when headless
};

core::Result<MonitorView> makeMonitorView(const AppConfig& cfg,
                                          const core::StereoCalibration& calibration,
                                          renderer::Surface& surface) {
  MonitorView v;
  auto profile = renderer::resolveHmdProfile(cfg.hmd);
  if (!profile) return profile.error();
  v.display_profile = renderer::withResolution(*profile, surface.widthPx(), surface.heightPx());
  v.view.alignment_deg = cfg.renderer.alignment_deg;
  v.view.edge_fade_px = cfg.renderer.edge_fade_px;
  v.alignment_deg = cfg.renderer.alignment_deg;
  auto setup = renderer::makeDistortionSetup(v.display_profile, calibration, v.view);
  if (!setup) return setup.error();
  for (std::size_t e = 0; e < 2; ++e) {
    const renderer::EyeLens& lens = setup->eyes[e].lens;
    v.lens_centres_px[e] = renderer::lensCenterPx(lens) + Eigen::Vector2d(lens.viewport_x0_px, 0);
  }
  v.drawer.emplace(std::move(*setup), gpuOptions(cfg.renderer), calibration);
  if (renderer::Window* window = surface.window()) {
    renderer::LensTuning tuning;
    tuning.lens_separation_m = v.display_profile.lens_separation_m;
    tuning.alignment_deg = cfg.renderer.alignment_deg;
    auto h = renderer::Hud::create(*window, tuning, cfg.run.hud);
    if (!h) return h.error();
    v.hud = std::move(*h);
  }
  return v;
}

// The HUD's S key (save the lens tuning) and tuning keys (rebuild the mapping; the GPU pass
// follows with the next frame).
void takeHudRequests(MonitorView& v, const RenderLoopParts& p) {
  if (!v.hud) return;
  if (v.hud->takeSaveRequested()) {
    if (!p.tuning_file) {
      spdlog::warn("lens tuning not saved: start with --config FILE to have S save it there");
    } else if (auto st = renderer::saveTuning(*p.tuning_file, v.hud->tuning()); !st) {
      spdlog::error("lens tuning not saved: {}", st.error().message);
    } else {
      spdlog::info("lens tuning saved to {}", p.tuning_file->string());
    }
  }
  if (!v.hud->takeTuningChanged()) return;
  const renderer::HmdProfile tuned = renderer::tunedProfile(v.display_profile, v.hud->tuning());
  renderer::ViewOptions tuned_view = v.view;
  tuned_view.alignment_deg = v.hud->tuning().alignment_deg;
  v.alignment_deg = v.hud->tuning().alignment_deg;
  if (auto s = renderer::makeDistortionSetup(tuned, p.calibration, tuned_view)) {
    v.drawer->replaceSetup(*s);
  } else {
    spdlog::warn("lens tuning rejected: {}", s.error().message);
  }
}

// The monitor HUD's lines; the last (NETWORK) only with a network camera.
void updateStatusText(StatusText& text, const RenderLoopParts& p, const LoopControl& control,
                      const ViewSolver& solver, const teleop::FrameRecord& rec,
                      core::TimestampNs now_ns, std::uint64_t& head_samples_then) {
  if (!text.due(now_ns)) return;
  const teleop::RobotLoopStatus& rs = control.status_;
  std::optional<double> rate_hz;
  if (text.previousNs() != 0)
    rate_hz = double(rs.head_samples - head_samples_then) / core::nsToS(now_ns - text.previousNs());
  head_samples_then = rs.head_samples;
  const auto& head = solver.newestHead();
  text.line(0) = robotLine(rs);
  text.line(1) = "ROBOT LINK: " + p.link.statusLine();
  text.line(2) = cameraLine(p.camera);
  text.line(3) =
      control.reprojection_ && solver.capturePoseMissing()
          ? fmt::format(
                "VIEW: reprojection on (P) but NO CAMERA POSE at capture ({}): shown as "
                "captured, prediction {:.0f} ms",
                p.link.hasFeedback() ? "no arm feedback near it" : "link reports no pose",
                rs.horizon_ms)
          : fmt::format("VIEW: reprojection {} (P), correction {:.1f} deg, prediction {:.0f} ms",
                        control.reprojection_ ? "on" : "OFF", rec.correction_deg, rs.horizon_ms);
  text.line(4) =
      latencyLine(rec.predicted_display_ns,
                  solver.haveFrame() ? std::optional(solver.frame().capture_ns) : std::nullopt,
                  head ? std::optional(head->time_ns) : std::nullopt);
  text.line(5) = poseLine(p.robot_loop.poseSourceName(), rs, now_ns, rate_hz);
  text.line(6) = "AUDIO: " + audioLine(p.audio);
  std::size_t n = 7;
  if (p.network_status) text.line(n++) = "NETWORK: " + p.network_status();
  if (auto unsafe = unsafeLimitsLine(unlockedLimits(p.config)); !unsafe.empty())
    text.line(n++) = std::move(unsafe);
  if (const std::string t = p.telemetry_status ? p.telemetry_status() : ""; !t.empty())
    text.line(n++) = "TELEMETRY: " + t;
  text.publish(n);
}

}  // namespace

core::Result<RunSummary> runRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const RunConfig& rc = p.config.run;
  if (p.config.display.mode == renderer::DisplayMode::kOpenXr) {
#ifdef PERISCOPE_WITH_OPENXR
    return runOpenXrRenderLoop(p, hooks);
#else
    return core::Error{
        "display.mode = \"openxr\": this build has no OpenXR (configure with "
        "-DPERISCOPE_WITH_OPENXR=ON and libopenxr-dev installed)"};
#endif
  }
  auto surface_made = renderer::openSurface(p.config.display);
  if (!surface_made) return surface_made.error();
  renderer::Surface& surface = **surface_made;
  auto made = makeMonitorView(p.config, p.calibration, surface);
  if (!made) return made.error();
  MonitorView& v = *made;
  renderer::FrameDrawer& drawer = *v.drawer;

  LoopControl control(p.robot_loop);
  control.reprojection_ = rc.reprojection;
  // Every press is an event; the stop inputs act on their own thread, never through a frame.
  auto stop_inputs = startStopInputs(rc, surface.x11WindowId(), *p.stops);
  if (!stop_inputs) return stop_inputs.error();
  const bool space_watched = (*stop_inputs)->watchesWindowKeys();
  auto enable_inputs = startEnableInputs(p.robot_loop.enableMode(), p.config.enable, rc,
                                         surface.x11WindowId(), p.robot_loop);
  if (!enable_inputs) return enable_inputs.error();
  ViewSolver solver(p);
  renderer::DisplayClock clock(surface.refreshHz(), core::msToNs(rc.display_latency_ms));
  StatusText status_text;
  std::uint64_t status_head_samples = 0;
  RunStatsCollector stats;
  renderer::RgbImage readback;
  renderer::FrameTiming no_gpu_timing;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = rc.seconds > 0 ? start_ns + core::sToNs(rc.seconds) : 0;

  for (std::int64_t index = 0;
       !control.quit_ && !core::stopRequested() && (end_ns == 0 || core::Clock::nowNs() < end_ns);
       ++index) {
    const renderer::SurfaceEvents events = surface.pollEvents();
    if (events.close_requested) break;
    applyOperatorKeys(events.keys, control, space_watched);
    p.robot_loop.takeStatus(control.status_);
    takeHudRequests(v, p);
    solver.takeHeadUpdates();
    if (auto st = solver.takeFrame(drawer); !st) return st.error();

    teleop::FrameRecord rec;
    rec.display_index = index;
    rec.hold = control.status_.hold;
    rec.reprojection = control.reprojection_;
    const core::TimestampNs now_ns = core::Clock::nowNs();
    rec.predicted_display_ns = clock.predictDisplayNs(now_ns);
    const Eigen::Matrix3d delta_R =
        solver.monitorView(rec, rec.predicted_display_ns, control.reprojection_);

    surface.beginFrame();
    const bool drawn = drawer.ready() && solver.haveFrame();
    if (drawn) drawer.draw({delta_R, delta_R}, v.alignment_deg);
    renderer::FrameTiming& timing = drawn ? drawer.timing() : no_gpu_timing;
    if (v.hud) {
      updateStatusText(status_text, p, control, solver, rec, now_ns, status_head_samples);
      v.hud->draw(timing, status_text.shown(), v.lens_centres_px);
    }
    surface.present(timing);
    drawer.pollGpuTiming();
    recordStageTimes(rec, timing);
    rec.swap_ns = timing.swap_ns;
    rec.missed_vsync = timing.missed_vsync;
    clock.onPresent(timing.swap_ns);

    if (p.frames_csv) p.frames_csv->pushRecord(rec);
    stats.add(rec, clock.displayLatencyNs());
    if (hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0 &&
        surface.readBack(readback).ok())
      hooks.on_readback(readback, rec);
    if (hooks.on_frame) hooks.on_frame(rec, control);
    surface.waitForNextRefresh();
  }

  return summarizeRun(p, stats, start_ns, solver, control.status_);
}

}  // namespace periscope::app::run
