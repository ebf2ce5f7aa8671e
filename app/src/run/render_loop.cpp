// app/src/run/render_loop.cpp — one displayed frame per iteration, paced by vsync (or the refresh
// rate when headless).
#include "app/src/run/render_loop.h"

#include <GL/glew.h>
#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <optional>
#include <string>

#include "app/src/run/frame_record.h"
#include "app/src/run/openxr_render_loop.h"
#include "app/src/run/operator_input.h"
#include "audio/supervisor.h"
#include "core/stop_signal.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/frame_timing.h"
#include "renderer/headless_context.h"
#include "renderer/hud.h"
#include "renderer/lens_model.h"
#include "renderer/lens_tuning.h"
#include "renderer/renderer_config.h"
#include "renderer/window.h"
#include "tracking/head_mapping.h"
#include "tracking/pose_predictor.h"

namespace periscope::app::run {

Eigen::Matrix3d reprojectionRotation(const Eigen::Quaterniond& R_base_camera_desired,
                                     const Eigen::Quaterniond& R_base_camera_captured) {
  // Camera tool frame (x right, y up, looks along -z) -> optical frame (x right, y down, z fwd).
  const Eigen::Matrix3d R_camera_opt = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Matrix3d R_base_opt_desired =
      R_base_camera_desired.toRotationMatrix() * R_camera_opt;
  const Eigen::Matrix3d R_base_opt_captured =
      R_base_camera_captured.toRotationMatrix() * R_camera_opt;
  return R_base_opt_captured.transpose() * R_base_opt_desired;
}

namespace {

// Where frames go: the headset's window, or an offscreen framebuffer when headless.
struct Surface {
  std::unique_ptr<renderer::Window> window;
  std::unique_ptr<renderer::HeadlessContext> headless;
  std::unique_ptr<renderer::OffscreenTarget> offscreen;
  int width_px = 0, height_px = 0;
  double refresh_hz = 75;

  void bind() {
    if (window) {
      window->bindFramebuffer();
    } else {
      offscreen->bind();
    }
    glViewport(0, 0, width_px, height_px);
  }
};

core::Result<Surface> openSurface(const renderer::DisplayConfig& d) {
  Surface s;
  s.refresh_hz = d.refresh_hz;
  if (d.mode == "headless") {
    auto ctx = renderer::HeadlessContext::create();
    if (!ctx) return ctx.error();
    s.headless = std::move(*ctx);
    s.headless->makeCurrent();
    if (auto st = renderer::loadGlFunctions(); !st) return st.error();
    auto target = renderer::OffscreenTarget::create(d.window_width_px, d.window_height_px);
    if (!target) return target.error();
    s.offscreen = std::move(*target);
    s.width_px = d.window_width_px;
    s.height_px = d.window_height_px;
    spdlog::info("display: headless {}x{} ({})", s.width_px, s.height_px,
                 s.headless->description());
    return s;
  }
  renderer::WindowOptions wo;
  wo.fullscreen = d.mode == "fullscreen";
  wo.monitor = d.monitor;
  wo.width_px = d.window_width_px;
  wo.height_px = d.window_height_px;
  wo.vsync = d.vsync;
  wo.refresh_hz = d.refresh_hz;
  wo.title = "Periscope";
  auto w = renderer::Window::open(wo);
  if (!w) {
    return core::Error{w.error().message + " (display.mode = \"" + d.mode +
                       "\"; without a display use --headless, or set DISPLAY)"};
  }
  s.window = std::move(*w);
  s.width_px = s.window->framebufferWidthPx();
  s.height_px = s.window->framebufferHeightPx();
  spdlog::info("display: {} {}x{}",
               wo.fullscreen ? "fullscreen on " + s.window->monitorName() : std::string("window"),
               s.width_px, s.height_px);
  return s;
}

}  // namespace

std::string robotLine(const RobotLoopStatus& s) {
  if (s.emergency_stop) return "ARM: EMERGENCY STOP (X releases, then E engages)";
  if (!s.engaged) return "ARM: disengaged, holding (E engages)";
  if (s.hold) {
    return fmt::format("ARM: engaged, HOLD: {}", robotlink::holdReasonName(s.hold_reason));
  }
  return fmt::format("ARM: engaged, tracking (cond {:.0f})", s.condition_number);
}

// Without a prefix: the HUD adds "AUDIO: ", the summary "audio:".
std::string audioLine(const audio::AudioSupervisor* a) {
  if (!a) return "off";
  const audio::SupervisorState s = a->state();
  if (!s.running || !s.status) {
    return "no sound (" + (s.last_error.empty() ? std::string("opening") : s.last_error) + ")";
  }
  const auto& m = s.status->meters;
  std::string line =
      fmt::format("L {:5.1f} dB R {:5.1f} dB, {:.1f} ms, {} underruns", m.peak_left_db,
                  m.peak_right_db, s.status->buffering_latency_ms, s.status->underrun_count);
  if (const auto& net = s.status->stream) {  // audio.input = "network"
    line += fmt::format(", network {}", audio::streamInputStateName(net->state));
    if (net->state == audio::StreamInputState::kStalled) line += " (silence)";
    line += fmt::format(", {} lost", net->packets_lost);
    if (net->network_delay_ms >= 0) line += fmt::format(", delay {:.1f} ms", net->network_delay_ms);
  }
  return line;
}

void takeHeadUpdates(RenderLoopParts& p, tracking::HeadToRobotMapping& mapping,
                     tracking::PosePredictor& predictor, std::optional<core::Pose>& newest_head) {
  core::Pose recentre_head;
  if (p.recentres.take(recentre_head)) {
    mapping.recentre(recentre_head);
    predictor.reset();
  }
  if (auto h = p.head_history.newest(); h && (!newest_head || h->time_ns > newest_head->time_ns)) {
    newest_head = *h;
    predictor.addSample(*h);
  }
}

core::Result<RunSummary> runRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const AppConfig& cfg = p.config;
  const RunConfig& rc = cfg.run;
  if (cfg.display.mode == "openxr") {
#ifdef PERISCOPE_WITH_OPENXR
    return runOpenXrRenderLoop(p, hooks);
#else
    return core::Error{
        "display.mode = \"openxr\": this build has no OpenXR (configure with "
        "-DPERISCOPE_WITH_OPENXR=ON and libopenxr-dev installed)"};
#endif
  }
  auto surface = openSurface(cfg.display);
  if (!surface) return surface.error();

  auto profile = renderer::resolveHmdProfile(cfg.hmd);
  if (!profile) return profile.error();
  const renderer::HmdProfile display_profile =
      renderer::withResolution(*profile, surface->width_px, surface->height_px);
  renderer::ViewOptions view;
  view.alignment_deg = cfg.renderer.alignment_deg;
  view.edge_fade_px = cfg.renderer.edge_fade_px;
  auto setup = renderer::makeDistortionSetup(display_profile, p.calibration, view);
  if (!setup) return setup.error();
  std::array<Eigen::Vector2d, 2> lens_centres;
  for (int e = 0; e < 2; ++e) {
    const renderer::EyeLens& lens = setup->eyes[static_cast<std::size_t>(e)].lens;
    lens_centres[static_cast<std::size_t>(e)] =
        renderer::lensCenterPx(lens) + Eigen::Vector2d(lens.viewport_x0_px, 0);
  }

  std::unique_ptr<renderer::Hud> hud;
  if (surface->window) {
    renderer::LensTuning tuning;
    tuning.lens_separation_m = display_profile.lens_separation_m;
    tuning.alignment_deg = cfg.renderer.alignment_deg;
    auto h = renderer::Hud::create(*surface->window, tuning, rc.hud);
    if (!h) return h.error();
    hud = std::move(*h);
  }

  renderer::GpuRendererOptions ro;
  ro.shader_dir = cfg.renderer.shader_dir;
  ro.pbo_count = cfg.renderer.pbo_count;
  ro.lens_table = cfg.renderer.lens_table;
  ro.mesh_cell_px = cfg.renderer.mesh_cell_px;
  std::array<double, 2> alignment_deg = cfg.renderer.alignment_deg;
  std::unique_ptr<renderer::DistortionRenderer> gpu;  // made for the first frame's format
  int gpu_w = 0, gpu_h = 0;
  core::PixelFormat gpu_format = core::PixelFormat::kBgr8;

  // The render thread's own predictor and mapping, fed from the pose loop's history and
  // recentre events, so both threads map the head identically.
  tracking::PosePredictor predictor(cfg.prediction);
  tracking::HeadToRobotMapping mapping = p.robot_loop.initialMapping();
  std::optional<core::Pose> newest_head;

  LoopControl control(p.robot_loop);
  control.reprojection_ = rc.reprojection;
  // Every press is an event; the stop inputs act on their own thread, never through a frame.
  std::unique_ptr<KeyEvents> keys;
  if (surface->window) keys = std::make_unique<KeyEvents>(surface->window->glfwHandle());
  EstopInputOptions eo;
  eo.x11_window = surface->window ? x11WindowOf(surface->window->glfwHandle()) : 0;
  eo.joystick_device = rc.estop_joystick_device;
  eo.joystick_button = rc.estop_joystick_button;
  eo.realtime_priority = rc.estop_realtime_priority;
  const bool default_socket = rc.estop_socket.empty();
  if (rc.estop_socket != "off")
    eo.socket_path = default_socket ? defaultEstopSocketPath() : rc.estop_socket;
  RobotLoop& robot_loop = p.robot_loop;
  const auto on_stop = [&robot_loop](core::TimestampNs event_ns, EstopSource) {
    robot_loop.emergencyStop(event_ns);
  };
  auto estop_inputs = EstopInputs::start(eo, on_stop);
  if (!estop_inputs && default_socket && !eo.socket_path.empty()) {
    spdlog::warn("{}; `periscope estop` will not reach this run", estop_inputs.error().message);
    eo.socket_path.clear();
    estop_inputs = EstopInputs::start(eo, on_stop);
  }
  if (!estop_inputs) return estop_inputs.error();
  if (!eo.socket_path.empty())
    spdlog::info("e-stop: `periscope estop` sends to {}", eo.socket_path);
  const bool space_watched = (*estop_inputs)->watchesWindowKeys();
  RunStatsCollector stats;
  core::StereoFrame frame;  // the one on the GPU
  bool have_frame = false;
  std::uint64_t frames_shown = 0;
  renderer::RgbImage readback;
  renderer::FrameTiming no_gpu_timing;
  const core::DurationNs period_ns = static_cast<core::DurationNs>(1e9 / surface->refresh_hz);
  const core::DurationNs display_latency_ns = core::msToNs(rc.display_latency_ms);
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = rc.seconds > 0 ? start_ns + core::sToNs(rc.seconds) : 0;
  core::TimestampNs last_swap_ns = 0;
  core::TimestampNs next_refresh_ns = 0;  // headless: the emulated display's refresh grid
  double frame_interval_ns = static_cast<double>(period_ns);
  renderer::VsyncMonitor headless_vsync(surface->refresh_hz);  // the window has its own
  std::int64_t index = 0;
  std::string upload_error;
  // The last line is the network camera's (clock offset, loss), shown only with one.
  std::array<std::string, 8> lines;
  std::array<std::string_view, 8> line_views;
  const std::size_t shown_lines = p.network_status ? lines.size() : lines.size() - 1;
  core::TimestampNs status_text_ns = 0;
  std::uint64_t status_text_head_samples = 0;
  double pose_rate_hz = 0;

  while (!control.quit_ && !core::stopRequested() &&
         (end_ns == 0 || core::Clock::nowNs() < end_ns)) {
    if (surface->window) {
      if (surface->window->pollClose()) break;
      for (const int key : keys->drain()) {
        switch (key) {
          case GLFW_KEY_SPACE:
            // Normally already done by the stop-input thread the moment X delivered the key.
            if (!space_watched) control.command(OperatorCommand::kEmergencyStop);
            break;
          case GLFW_KEY_E:
            control.command(OperatorCommand::kToggleEngage);
            break;
          case GLFW_KEY_X:
            control.command(OperatorCommand::kReleaseStop);
            break;
          case GLFW_KEY_R:
            control.command(OperatorCommand::kRecentre);
            break;
          case GLFW_KEY_UP:
            control.command(OperatorCommand::kHorizonUp);
            break;
          case GLFW_KEY_DOWN:
            control.command(OperatorCommand::kHorizonDown);
            break;
          case GLFW_KEY_P:
            control.reprojection_ = !control.reprojection_;
            break;
          case GLFW_KEY_Q:
            control.quit_ = true;
            break;
          default:
            break;
        }
      }
    }
    p.robot_loop.takeStatus(control.status_);
    if (hud && hud->takeSaveRequested()) {
      if (!p.tuning_file) {
        spdlog::warn("lens tuning not saved: start with --config FILE to have S save it there");
      } else if (auto st = renderer::saveTuning(*p.tuning_file, hud->tuning()); !st) {
        spdlog::error("lens tuning not saved: {}", st.error().message);
      } else {
        spdlog::info("lens tuning saved to {}", p.tuning_file->string());
      }
    }
    if (hud && hud->takeTuningChanged()) {
      // Live lens tuning: rebuild the mapping; the GPU objects follow with the next frame.
      const renderer::HmdProfile tuned = renderer::tunedProfile(display_profile, hud->tuning());
      renderer::ViewOptions tuned_view = view;
      tuned_view.alignment_deg = hud->tuning().alignment_deg;
      alignment_deg = hud->tuning().alignment_deg;
      if (auto s = renderer::makeDistortionSetup(tuned, p.calibration, tuned_view)) {
        *setup = std::move(*s);
        gpu.reset();
      } else {
        spdlog::warn("lens tuning rejected: {}", s.error().message);
      }
    }

    takeHeadUpdates(p, mapping, predictor, newest_head);

    FrameRecord rec;
    rec.display_index = index;
    rec.hold = control.status_.hold;
    rec.reprojection = control.reprojection_;
    const bool new_frame = p.mailbox.takeNewest(frame);
    if (new_frame || (have_frame && !gpu)) {
      if (!gpu || gpu_w != frame.width_px || gpu_h != frame.height_px ||
          gpu_format != frame.format) {
        // First frame, or the source changed geometry: (re)build the mapping and GPU objects.
        renderer::DistortionSetup s = *setup;
        s.frame_w_px = frame.width_px;
        s.frame_h_px = frame.height_px;
        auto made = renderer::DistortionRenderer::create(s, frame.format, ro);
        if (!made) return made.error();
        gpu = std::move(*made);
        gpu_w = frame.width_px;
        gpu_h = frame.height_px;
        gpu_format = frame.format;
      }
      if (auto st = gpu->upload(frame); !st) {
        if (upload_error != st.error().message)
          spdlog::error("frame upload: {}", st.error().message);
        upload_error = st.error().message;
      } else {
        have_frame = true;
        if (new_frame) ++frames_shown;
      }
    }

    // When will this frame's photons appear? One refresh after the last swap, plus scan-out.
    const core::TimestampNs now_ns = core::Clock::nowNs();
    // A loop that keeps up swaps once per refresh; one that does not (software GL, a loaded
    // machine) swaps once per measured frame interval, and predicting for the nominal refresh
    // would show the head where it was, not where it is.
    const core::DurationNs interval_ns =
        std::max<core::DurationNs>(period_ns, static_cast<core::DurationNs>(frame_interval_ns));
    core::TimestampNs display_ns = (last_swap_ns != 0 ? last_swap_ns : now_ns) + interval_ns;
    while (display_ns < now_ns) display_ns += period_ns;
    display_ns += display_latency_ns;
    rec.predicted_display_ns = display_ns;

    Eigen::Matrix3d delta_R = Eigen::Matrix3d::Identity();
    if (have_frame) {
      const auto captured = recordShownFrame(rec, frame, p.camera_history);
      if (control.reprojection_ && captured && newest_head && mapping.centred()) {
        core::Pose head = *newest_head;
        if (rc.prediction) {
          if (auto pred = predictor.predictAt(display_ns)) {
            head.position_mm = pred->position_mm;
            head.orientation = pred->orientation;
          }
        }
        const core::Pose desired = mapping.map(head);
        delta_R = reprojectionRotation(desired.orientation, captured->orientation);
        rec.view = desired.orientation;
        rec.correction_deg = core::radToDeg(Eigen::AngleAxisd(delta_R).angle());
      }
      if (newest_head) rec.pose_sample_ns = newest_head->time_ns;
    }

    surface->bind();
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    renderer::FrameTiming* timing = &no_gpu_timing;
    if (gpu && have_frame) {
      gpu->setEyeRotations(
          renderer::composeEyeRotation(p.calibration.left, delta_R, alignment_deg[0]),
          renderer::composeEyeRotation(p.calibration.right, delta_R, alignment_deg[1]));
      gpu->draw();
      timing = &gpu->timing();
    }
    if (hud && now_ns - status_text_ns >= 200 * core::kNsPerMs) {
      // The status text is rebuilt at 5 Hz, not per frame: formatting allocates, and the
      // operator cannot read faster anyway.
      const RobotLoopStatus& rs = control.status_;
      if (status_text_ns != 0) {
        pose_rate_hz = double(rs.head_samples - status_text_head_samples) /
                       core::nsToS(now_ns - status_text_ns);
      }
      status_text_head_samples = rs.head_samples;
      status_text_ns = now_ns;
      const capture::SourceStatus cs = p.camera.status();
      lines[0] = robotLine(control.status_);
      lines[1] = "ROBOT LINK: " + p.link.statusLine();
      lines[2] = fmt::format("CAMERA: {} {}{}", p.camera.name(), capture::sourceStateName(cs.state),
                             cs.reason.empty() ? "" : " (" + cs.reason + ")");
      lines[3] = fmt::format(
          "VIEW: reprojection {} (P), correction {:.1f} deg, prediction {:.0f} ms",
          control.reprojection_ ? "on" : "OFF", rec.correction_deg, control.status_.horizon_ms);
      const auto ms = [](bool known, core::DurationNs ns) {
        return known ? fmt::format("{:.1f} ms", core::nsToMs(ns)) : std::string("n/a");
      };
      lines[4] = fmt::format(
          "LATENCY: glass-to-glass {}, motion-to-photon {}",
          ms(have_frame, display_ns - frame.capture_ns),
          ms(newest_head.has_value(), newest_head ? display_ns - newest_head->time_ns : 0));
      lines[5] = rs.head_samples == 0
                     ? "POSE: " + p.robot_loop.poseSourceName() + ", no samples yet"
                     : fmt::format("POSE: {}, {:.0f} Hz, last sample {:.0f} ms ago",
                                   p.robot_loop.poseSourceName(), pose_rate_hz,
                                   core::nsToMs(now_ns - rs.last_head_ns));
      lines[6] = "AUDIO: " + audioLine(p.audio);
      if (p.network_status) lines[7] = "NETWORK: " + p.network_status();
      for (std::size_t i = 0; i < lines.size(); ++i) line_views[i] = lines[i];
    }
    if (hud)
      hud->draw(*timing, std::span<const std::string_view>(line_views.data(), shown_lines),
                lens_centres);
    if (surface->window) {
      surface->window->swap(*timing);
    } else {
      // Headless: finish the frame, then wait for the next "refresh" like a vsync'd swap would.
      glFinish();
      timing->swap_ns = core::Clock::nowNs();
      timing->missed_vsync = headless_vsync.onSwap(timing->swap_ns);
    }
    if (gpu) gpu->pollGpuTiming();
    rec.upload_ms = timing->upload_ms;
    rec.draw_ms = timing->draw_ms;
    rec.gpu_ms = timing->gpu_ms;
    rec.swap_ns = timing->swap_ns;
    rec.missed_vsync = timing->missed_vsync;
    if (last_swap_ns != 0) {
      // Smoothed over ~8 frames: follows a change of pace within a few frames, ignores one hitch.
      frame_interval_ns += 0.125 * (double(timing->swap_ns - last_swap_ns) - frame_interval_ns);
    }
    last_swap_ns = timing->swap_ns;

    if (p.frames_csv) p.frames_csv->pushRecord(rec);
    stats.add(rec, display_latency_ns);
    if (hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0) {
      if (surface->offscreen) {
        surface->offscreen->readBack(readback);
        hooks.on_readback(readback, rec);
      } else if (surface->window->screenshot(readback).ok()) {
        hooks.on_readback(readback, rec);
      }
    }
    if (hooks.on_frame) hooks.on_frame(rec, control);
    if (!surface->window) {
      // The next refresh on a fixed grid, as a vsync'd swap waits for: a late frame waits for
      // the refresh after it, not a whole period more.
      if (next_refresh_ns == 0) next_refresh_ns = last_swap_ns;
      while (next_refresh_ns <= core::Clock::nowNs()) next_refresh_ns += period_ns;
      core::Clock::sleepUntilNs(next_refresh_ns);
    }
    ++index;
  }

  RunSummary summary;
  summary.frames = stats.frames();
  summary.seconds = core::nsToS(core::Clock::nowNs() - start_ns);
  summary.missed_vsyncs = stats.missedVsyncs();
  summary.camera_frames_shown = frames_shown;
  summary.targets_sent = control.status_.targets_sent;
  summary.stages = stats.distributions();
  summary.audio_status = p.audio ? audioLine(p.audio) : "off";
  summary.pose_status = poseStatusLine(
      p.robot_loop.poseSourceName(), control.status_.head_samples, summary.seconds,
      control.status_.head_samples > 0 ? core::Clock::nowNs() - control.status_.last_head_ns : -1);
  return summary;
}

}  // namespace periscope::app::run
