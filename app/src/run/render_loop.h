// app/src/run/render_loop.h — the display side of `periscope run`: the display target
// display.mode names (target_wiring.h: a window, headless, or an OpenXR session), the stop and
// enable inputs started on its window, and the run's one display loop over them
// (teleop/display_loop.h: newest camera frame, the head predicted to the frame's display time,
// reprojection against the camera's pose at capture, distortion, HUD, present, frames.csv).
// Runs on the calling thread (GLFW wants the main thread) until quit, the target ends (window
// closed, session exited), SIGINT/SIGTERM or run.seconds; then the summary of its frames.
#pragma once

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_hooks.h"
#include "app/src/run/run_summary.h"
#include "core/result.h"

namespace periscope::app::run {

core::Result<RunSummary> runRenderLoop(RenderLoopParts& parts, const RunHooks& hooks);

}  // namespace periscope::app::run
