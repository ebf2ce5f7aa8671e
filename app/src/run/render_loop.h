// app/src/run/render_loop.h — the render thread of `periscope run`, the run's one display loop:
// newest camera frame, head orientation predicted for the frame's display time, reprojection
// against the camera's pose at capture, single-pass distortion, HUD, present, frames.csv.
//
// It draws to one display target (renderer/display_target.h: a window, headless, or an OpenXR
// session; target_wiring.h opens the one display.mode names), which paces the frames and gives
// each its predicted display time; a view solver (view_solver.h) says which frame, which head
// and which reprojection. Runs on the calling thread (GLFW wants the main thread) until quit, the
// target ends (window closed, session exited), SIGINT/SIGTERM or run.seconds. Never blocks on
// the robot, the camera or the disk: it only reads mailboxes and pose histories. Without a new
// camera frame it redraws the last one (or black with the HUD's "no signal") so the display
// keeps refreshing. When the operator stops seeing the view (an OpenXR session no longer
// visible), the arm disengages until the operator engages again.
#pragma once

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_hooks.h"
#include "app/src/run/run_summary.h"
#include "core/result.h"

namespace periscope::app::run {

core::Result<RunSummary> runRenderLoop(RenderLoopParts& parts, const RunHooks& hooks);

}  // namespace periscope::app::run
