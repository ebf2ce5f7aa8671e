// app/src/run/render_loop.cpp — the display side of `periscope run` wired: the display target
// display.mode names, the stop and enable inputs on its window, the display loop
// (teleop/display_loop.h) over them, and the summary of its frames.
#include "app/src/run/render_loop.h"

#include <string>

#include "app/src/run/enable_wiring.h"
#include "app/src/run/input_wiring.h"
#include "app/src/run/loop_summary.h"
#include "app/src/run/target_wiring.h"
#include "teleop/display_loop.h"

namespace periscope::app::run {
namespace {

teleop::DisplayLoopParts loopParts(RenderLoopParts& p, WiredTarget& wired, bool space_watched) {
  teleop::DisplayLoopParts lp{*wired.target, p.link, p.robot_loop,    p.camera,
                              p.mailbox,     p.head, p.camera_history};
  lp.frames_csv = p.frames_csv;
  lp.reprojection = p.config.run.reprojection;
  lp.prediction = p.config.run.prediction;
  lp.seconds = p.config.run.seconds;
  lp.head_from_target = wired.head_from_target;
  lp.space_watched = space_watched;
  lp.unlocked_limits = unlockedLimits(p.config);
  lp.audio_status = [audio = p.audio] { return audioLine(audio); };
  lp.network_status = p.network_status;
  lp.telemetry_status = p.telemetry_status;
  lp.controller_text = wired.controller_text;
  return lp;
}

}  // namespace

core::Result<RunSummary> runRenderLoop(RenderLoopParts& p, const RunHooks& hooks) {
  const RunConfig& rc = p.config.run;
  auto wired = openDisplayTarget(p, hooks);
  if (!wired) return wired.error();
  // Every press is an event; the stop inputs act on their own thread, never through a frame.
  // Declared after the target: stopped before it goes (an OpenXR controller read included).
  const unsigned long window = wired->target->x11WindowId();
  auto stop_inputs = startStopInputs(rc, window, *p.stops);
  if (!stop_inputs) return stop_inputs.error();
  auto enable_inputs = startEnableInputs(p.robot_loop.enableMode(), p.config.enable, rc, window,
                                         p.robot_loop, wired->read_controller);
  if (!enable_inputs) return enable_inputs.error();

  teleop::DisplayLoopParts lp = loopParts(p, *wired, (*stop_inputs)->watchesWindowKeys());
  RunStatsCollector stats;
  auto loop = teleop::runDisplayLoop(
      lp, hooks, [&stats](const teleop::FrameRecord& rec, core::DurationNs display_latency_ns) {
        stats.add(rec, display_latency_ns);
      });
  if (!loop) return loop.error();
  RunSummary summary = summarizeRun(p, stats, *loop);
  if (*enable_inputs) {
    const std::string inputs = enableInputsText(**enable_inputs, p.config.enable);
    summary.arm_status += "; enable inputs: " + (inputs.empty() ? "none" : inputs);
    if ((*enable_inputs)->readsController() && wired->controller_text)
      summary.arm_status += "; " + wired->controller_text();
  }
  return summary;
}

}  // namespace periscope::app::run
