// teleop/src/display_loop.cpp — one displayed frame per iteration on the run's display target.
#include "teleop/display_loop.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <span>
#include <string>

#include "core/stop_signal.h"
#include "teleop/status_text.h"
#include "teleop/view_solver.h"

namespace periscope::teleop {
namespace {

// The render thread's RunControl: commands go to the robot loop, which acts on an emergency
// stop at once; quit and reprojection are read by the loop every frame.
class LoopControl final : public RunControl {
 public:
  explicit LoopControl(RobotLoop& loop) : loop_(loop) {}
  void command(OperatorCommand c) override { loop_.command(c); }
  void quit() override { quit_ = true; }
  void setReprojection(bool on) override { reprojection_ = on; }
  const RobotLoopStatus& robotStatus() const override { return status_; }

  RobotLoop& loop_;
  RobotLoopStatus status_;
  bool quit_ = false;
  bool reprojection_ = true;
};

// The target's keys, oldest first: Space emergency stop (only when the stop-input thread does
// not read it: it has already acted), E engage/disengage, X release the stop, R recentre,
// Up/Down prediction horizon, P reprojection on/off, Q quit. The HUD reads its own keys (H, lens
// tuning, S); Escape closes the window.
void applyOperatorKeys(std::span<const renderer::Key> keys, LoopControl& control,
                       bool space_watched) {
  using renderer::Key;
  for (const Key key : keys) {
    switch (key) {
      case Key::kSpace:
        if (!space_watched) control.command(OperatorCommand::kEmergencyStop);
        break;
      case Key::kE:
        control.command(OperatorCommand::kToggleEngage);
        break;
      case Key::kX:
        control.command(OperatorCommand::kReleaseStop);
        break;
      case Key::kR:
        control.command(OperatorCommand::kRecentre);
        break;
      case Key::kUp:
        control.command(OperatorCommand::kHorizonUp);
        break;
      case Key::kDown:
        control.command(OperatorCommand::kHorizonDown);
        break;
      case Key::kP:
        control.reprojection_ = !control.reprojection_;
        break;
      case Key::kQ:
        control.quit_ = true;
        break;
      default:
        break;
    }
  }
}

// What the loop keeps from frame to frame besides the target.
struct LoopState {
  explicit LoopState(DisplayLoopParts& p)
      : solver(p.head, p.mailbox, p.robot_loop, p.camera_history, p.prediction),
        control(p.robot_loop) {}
  ViewSolver solver;
  LoopControl control;
  StatusText status_text;
  std::uint64_t status_head_samples = 0;
  renderer::RgbImage readback;
  renderer::FrameTiming no_gpu_timing;
  bool was_showing = false;
  std::optional<core::Error> failure;
};

std::string viewLine(const DisplayLoopParts& p, const LoopState& s, const FrameRecord& rec) {
  const RobotLoopStatus& rs = s.control.status_;
  if (s.control.reprojection_ && s.solver.capturePoseMissing())
    return fmt::format(
        "VIEW: reprojection on (P) but NO CAMERA POSE at capture ({}): shown as captured, "
        "prediction {:.0f} ms",
        p.link.hasFeedback() ? "no arm feedback near it" : "link reports no pose", rs.horizon_ms);
  return fmt::format("VIEW: reprojection {} (P), correction {:.1f} deg, prediction {:.0f} ms",
                     s.control.reprojection_ ? "on" : "OFF", rec.correction_deg, rs.horizon_ms);
}

// The target's own line; in hold-to-run an OpenXR one says what the controller enable is bound to.
std::string targetLine(const DisplayLoopParts& p, const RobotLoopStatus& rs) {
  std::string line = p.target.statusLine();
  if (!line.empty() && p.controller_text && rs.enable_mode == EnableMode::kHoldToRun)
    line += "; " + p.controller_text();
  return line;
}

std::optional<double> headRateHz(LoopState& s, core::TimestampNs now_ns) {
  const RobotLoopStatus& rs = s.control.status_;
  std::optional<double> rate_hz;
  if (s.status_text.previousNs() != 0)
    rate_hz = double(rs.head_samples - s.status_head_samples) /
              core::nsToS(now_ns - s.status_text.previousNs());
  s.status_head_samples = rs.head_samples;
  return rate_hz;
}

// The HUD's lines, at 5 Hz; each optional line only where it has something to say.
void updateStatusText(LoopState& s, const DisplayLoopParts& p, const FrameRecord& rec,
                      core::TimestampNs now_ns) {
  StatusText& text = s.status_text;
  if (!text.due(now_ns)) return;
  const RobotLoopStatus& rs = s.control.status_;
  const std::optional<double> rate_hz = headRateHz(s, now_ns);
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
  if (std::string t = targetLine(p, rs); !t.empty()) text.line(n++) = std::move(t);
  text.line(n++) = poseLine(p.robot_loop.poseSourceName(), rs, now_ns, rate_hz);
  text.line(n++) = "AUDIO: " + (p.audio_status ? p.audio_status() : std::string("off"));
  if (p.network_status) text.line(n++) = "NETWORK: " + p.network_status();
  if (auto unsafe = unsafeLimitsLine(p.unlocked_limits); !unsafe.empty())
    text.line(n++) = std::move(unsafe);
  if (const std::string t = p.telemetry_status ? p.telemetry_status() : ""; !t.empty())
    text.line(n++) = "TELEMETRY: " + t;
  text.publish(n);
  p.target.setHud(text.shown());
}

// The operator no longer sees the camera (headset asleep or taken off, session stopping or
// lost): the arm disengages and holds whatever the head source does, and stays so until the
// operator engages again with the view back.
void watchShowing(LoopState& s, const renderer::TargetEvents& ev) {
  if (s.was_showing && !ev.showing) {
    s.control.command(OperatorCommand::kDisengage);
    spdlog::warn("display: the headset no longer shows the view ({}): arm disengaged, robot holds",
                 ev.not_showing);
  }
  s.was_showing = ev.showing;
}

// Begins the frame and fills what its record knows before the draw. False: the loop ends.
bool beginFrame(LoopState& s, DisplayLoopParts& p, renderer::TargetFrame& f, FrameRecord& rec,
                std::int64_t index) {
  p.robot_loop.takeStatus(s.control.status_);
  s.solver.takeHeadUpdates();
  if (auto st = p.target.beginFrame(f); !st) {
    s.control.command(OperatorCommand::kDisengage);
    spdlog::warn("display: no more frames: arm disengaged, robot holds");
    s.failure = st.error();
    return false;
  }
  rec.display_index = index;
  rec.hold = s.control.status_.hold;
  rec.reprojection = s.control.reprojection_;
  rec.predicted_display_ns = f.predicted_display_ns;
  if (auto st = s.solver.takeFrame(p.target.drawer(), p.target.canUpload()); !st) {
    s.failure = st.error();
    return false;
  }
  return true;
}

// One frame on the target: view, draw, HUD, present, record. False: the loop ends (s.failure).
bool displayFrame(LoopState& s, DisplayLoopParts& p, const RunHooks& hooks, std::int64_t index,
                  const std::function<void(const FrameRecord&, core::DurationNs)>& on_record) {
  renderer::DisplayTarget& target = p.target;
  renderer::TargetFrame f;
  FrameRecord rec;
  if (!beginFrame(s, p, f, rec, index)) return false;
  const Eigen::Matrix3d delta_R =
      s.solver.view(rec, f.predicted_display_ns, p.head_from_target ? f.head : std::nullopt,
                    f.begun_ns, s.control.reprojection_);
  updateStatusText(s, p, rec, core::Clock::nowNs());
  const bool drawn =
      f.should_render && f.views_valid && target.drawer().ready() && s.solver.haveFrame();
  if (drawn) target.drawEyes(f, delta_R);
  renderer::FrameTiming& timing = drawn ? target.drawer().timing() : s.no_gpu_timing;
  const bool want_readback =
      hooks.readback_every > 0 && hooks.on_readback && index % hooks.readback_every == 0;
  const bool read_back = target.endFrame(f, timing, want_readback ? &s.readback : nullptr);
  target.drawer().pollGpuTiming();
  rec.upload_ms = timing.upload_ms;
  rec.draw_ms = timing.draw_ms;
  rec.gpu_ms = timing.gpu_ms;
  rec.swap_ns = timing.swap_ns;
  rec.missed_vsync = timing.missed_vsync;
  if (p.frames_csv) p.frames_csv->pushRecord(rec);
  if (on_record) on_record(rec, target.displayLatencyNs());
  if (read_back) hooks.on_readback(s.readback, rec);
  if (hooks.on_frame) hooks.on_frame(rec, s.control);
  target.waitForNextRefresh();
  return true;
}

}  // namespace

core::Result<DisplayLoopResult> runDisplayLoop(
    DisplayLoopParts& p, const RunHooks& hooks,
    const std::function<void(const FrameRecord&, core::DurationNs)>& on_record) {
  LoopState s(p);
  s.control.reprojection_ = p.reprojection;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  const core::TimestampNs end_ns = p.seconds > 0 ? start_ns + core::sToNs(p.seconds) : 0;
  std::int64_t index = 0;
  while (!s.control.quit_ && !core::stopRequested() &&
         (end_ns == 0 || core::Clock::nowNs() < end_ns)) {
    const renderer::TargetEvents ev = p.target.pollEvents();
    watchShowing(s, ev);
    if (ev.state == renderer::TargetState::kEnd) {
      s.failure = ev.failure;
      break;
    }
    applyOperatorKeys(ev.keys, s.control, p.space_watched);
    if (ev.state == renderer::TargetState::kWait) {
      // Not yet READY, or stopped (headset asleep): no frames; the pose source gives nothing
      // new, so the arm holds on its stale-input watchdog.
      core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
      continue;
    }
    if (!displayFrame(s, p, hooks, index++, on_record)) break;
  }
  if (s.failure) return *s.failure;
  DisplayLoopResult r;
  r.seconds = core::nsToS(core::Clock::nowNs() - start_ns);
  r.camera_frames_shown = s.solver.framesShown();
  r.reprojected_frames = s.solver.reprojectedFrames();
  r.frames_without_capture_pose = s.solver.framesWithoutCapturePose();
  r.robot = s.control.status_;
  return r;
}

}  // namespace periscope::teleop
