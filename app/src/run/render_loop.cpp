// app/src/run/render_loop.cpp — the one display loop: one displayed frame per iteration on the
// run's display target (a window, headless, or an OpenXR session), paced by the target.
#include "app/src/run/render_loop.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <string>

#include "app/src/run/enable_wiring.h"
#include "app/src/run/input_wiring.h"
#include "app/src/run/loop_summary.h"
#include "app/src/run/status_text.h"
#include "app/src/run/target_wiring.h"
#include "core/stop_signal.h"
#include "renderer/display_target.h"
#include "teleop/frame_record.h"
#include "teleop/view_solver.h"

namespace periscope::app::run {
namespace {

// What the loop keeps from frame to frame besides the target.
struct LoopState {
  explicit LoopState(RenderLoopParts& p)
      : solver(p.head, p.mailbox, p.robot_loop, p.camera_history, p.config.run.prediction),
        control(p.robot_loop) {}
  teleop::ViewSolver solver;
  LoopControl control;
  StatusText status_text;
  std::uint64_t status_head_samples = 0;
  RunStatsCollector stats;
  renderer::RgbImage readback;
  renderer::FrameTiming no_gpu_timing;
  bool was_showing = false;
  std::optional<core::Error> failure;
};

std::string viewLine(const RenderLoopParts& p, const LoopState& s, const teleop::FrameRecord& rec) {
  const teleop::RobotLoopStatus& rs = s.control.status_;
  if (s.control.reprojection_ && s.solver.capturePoseMissing())
    return fmt::format(
        "VIEW: reprojection on (P) but NO CAMERA POSE at capture ({}): shown as captured, "
        "prediction {:.0f} ms",
        p.link.hasFeedback() ? "no arm feedback near it" : "link reports no pose", rs.horizon_ms);
  return fmt::format("VIEW: reprojection {} (P), correction {:.1f} deg, prediction {:.0f} ms",
                     s.control.reprojection_ ? "on" : "OFF", rec.correction_deg, rs.horizon_ms);
}

// The target's own line; in hold-to-run an OpenXR one says what the controller enable is bound to.
std::string targetLine(const renderer::DisplayTarget& target, const WiredTarget& wired,
                       const teleop::RobotLoopStatus& rs) {
  std::string line = target.statusLine();
  if (!line.empty() && wired.controller_text && rs.enable_mode == teleop::EnableMode::kHoldToRun)
    line += "; " + wired.controller_text();
  return line;
}

// The HUD's lines, at 5 Hz; NETWORK only with a network camera, the target's line only where it
// has one.
void updateStatusText(LoopState& s, const RenderLoopParts& p, const WiredTarget& wired,
                      const teleop::FrameRecord& rec, core::TimestampNs now_ns) {
  StatusText& text = s.status_text;
  if (!text.due(now_ns)) return;
  const teleop::RobotLoopStatus& rs = s.control.status_;
  std::optional<double> rate_hz;
  if (text.previousNs() != 0)
    rate_hz =
        double(rs.head_samples - s.status_head_samples) / core::nsToS(now_ns - text.previousNs());
  s.status_head_samples = rs.head_samples;
  const auto& head = s.solver.newestHead();
  std::optional<core::TimestampNs> head_ns;
  if (rec.pose_sample_ns != 0)
    head_ns = rec.pose_sample_ns;
  else if (head)
    head_ns = head->time_ns;
  std::size_t n = 0;
  text.line(n++) = robotLine(rs);
  text.line(n++) = "ROBOT LINK: " + p.link.statusLine();
  text.line(n++) = cameraLine(p.camera);
  text.line(n++) = viewLine(p, s, rec);
  text.line(n++) = latencyLine(
      rec.predicted_display_ns,
      s.solver.haveFrame() ? std::optional(s.solver.frame().capture_ns) : std::nullopt, head_ns);
  if (std::string t = targetLine(*wired.target, wired, rs); !t.empty())
    text.line(n++) = std::move(t);
  text.line(n++) = poseLine(p.robot_loop.poseSourceName(), rs, now_ns, rate_hz);
  text.line(n++) = "AUDIO: " + audioLine(p.audio);
  if (p.network_status) text.line(n++) = "NETWORK: " + p.network_status();
  if (auto unsafe = unsafeLimitsLine(unlockedLimits(p.config)); !unsafe.empty())
    text.line(n++) = std::move(unsafe);
  if (const std::string t = p.telemetry_status ? p.telemetry_status() : ""; !t.empty())
    text.line(n++) = "TELEMETRY: " + t;
  text.publish(n);
  wired.target->setHud(text.shown());
}

// The operator no longer sees the camera (headset asleep or taken off, session stopping or
// lost): the arm disengages and holds whatever the head source does, and stays so until the
// operator engages again with the view back.
void watchShowing(LoopState& s, const renderer::TargetEvents& ev) {
  if (s.was_showing && !ev.showing) {
    s.control.command(teleop::OperatorCommand::kDisengage);
    spdlog::warn("display: the headset no longer shows the view ({}): arm disengaged, robot holds",
                 ev.not_showing);
  }
  s.was_showing = ev.showing;
}

// One frame on the target: view, draw, HUD, present, record. False: the loop ends (s.failure).
bool displayFrame(LoopState& s, RenderLoopParts& p, WiredTarget& wired, const RunHooks& hooks,
                  std::int64_t index) {
  renderer::DisplayTarget& target = *wired.target;
  p.robot_loop.takeStatus(s.control.status_);
  s.solver.takeHeadUpdates();
  renderer::TargetFrame f;
  if (auto st = target.beginFrame(f); !st) {
    s.control.command(teleop::OperatorCommand::kDisengage);
    spdlog::warn("display: no more frames: arm disengaged, robot holds");
    s.failure = st.error();
    return false;
  }
  teleop::FrameRecord rec;
  rec.display_index = index;
  rec.hold = s.control.status_.hold;
  rec.reprojection = s.control.reprojection_;
  rec.predicted_display_ns = f.predicted_display_ns;
  if (auto st = s.solver.takeFrame(target.drawer(), target.canUpload()); !st) {
    s.failure = st.error();
    return false;
  }
  const Eigen::Matrix3d delta_R =
      s.solver.view(rec, f.predicted_display_ns, wired.head_from_target ? f.head : std::nullopt,
                    f.begun_ns, s.control.reprojection_);
  updateStatusText(s, p, wired, rec, core::Clock::nowNs());
  const bool drawn =
      f.should_render && f.views_valid && target.drawer().ready() && s.solver.haveFrame();
  if (drawn) target.drawEyes(f, delta_R);
  renderer::FrameTiming& timing = drawn ? target.drawer().timing() : s.no_gpu_timing;
  const bool want_readback =
      hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0;
  const bool read_back = target.endFrame(f, timing, want_readback ? &s.readback : nullptr);
  target.drawer().pollGpuTiming();
  recordStageTimes(rec, timing);
  rec.swap_ns = timing.swap_ns;
  rec.missed_vsync = timing.missed_vsync;
  if (p.frames_csv) p.frames_csv->pushRecord(rec);
  s.stats.add(rec, target.displayLatencyNs());
  if (read_back) hooks.on_readback(s.readback, rec);
  if (hooks.on_frame) hooks.on_frame(rec, s.control);
  target.waitForNextRefresh();
  return true;
}

}  // namespace

core::Result<RunSummary> runRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const RunConfig& rc = p.config.run;
  auto wired = openDisplayTarget(p, hooks);
  if (!wired) return wired.error();
  renderer::DisplayTarget& target = *wired->target;
  spdlog::info("display: {}", target.description());
  LoopState s(p);
  s.control.reprojection_ = rc.reprojection;
  // Every press is an event; the stop inputs act on their own thread, never through a frame.
  // Declared after the target: stopped before it goes (an OpenXR controller read included).
  auto stop_inputs = startStopInputs(rc, target.x11WindowId(), *p.stops);
  if (!stop_inputs) return stop_inputs.error();
  const bool space_watched = (*stop_inputs)->watchesWindowKeys();
  auto enable_inputs =
      startEnableInputs(p.robot_loop.enableMode(), p.config.enable, rc, target.x11WindowId(),
                        p.robot_loop, wired->read_controller);
  if (!enable_inputs) return enable_inputs.error();
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = rc.seconds > 0 ? start_ns + core::sToNs(rc.seconds) : 0;

  for (std::int64_t index = 0; !s.control.quit_ && !core::stopRequested() &&
                               (end_ns == 0 || core::Clock::nowNs() < end_ns);) {
    const renderer::TargetEvents ev = target.pollEvents();
    watchShowing(s, ev);
    if (ev.state == renderer::TargetState::kEnd) {
      s.failure = ev.failure;
      break;
    }
    applyOperatorKeys(ev.keys, s.control, space_watched);
    if (ev.state == renderer::TargetState::kWait) {
      // Not yet READY, or stopped (headset asleep): no frames; the pose source gives nothing
      // new, so the arm holds on its stale-input watchdog.
      core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
      continue;
    }
    if (!displayFrame(s, p, *wired, hooks, index++)) break;
  }

  if (s.failure) return *s.failure;
  RunSummary summary = summarizeRun(p, s.stats, start_ns, s.solver, s.control.status_);
  if (*enable_inputs) {
    const std::string inputs = enableInputsText(**enable_inputs, p.config.enable);
    summary.arm_status += "; enable inputs: " + (inputs.empty() ? "none" : inputs);
    if ((*enable_inputs)->readsController() && wired->controller_text)
      summary.arm_status += "; " + wired->controller_text();
  }
  return summary;
}

}  // namespace periscope::app::run
