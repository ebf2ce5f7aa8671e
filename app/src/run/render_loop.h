// app/src/run/render_loop.h — the render thread of `periscope run`: newest camera frame, head
// orientation predicted for the frame's display time, reprojection against the camera's pose at
// capture, single-pass distortion, HUD, present, frames.csv.
//
// Composed of a display clock (renderer/display_clock.h), a view solver (view_solver.h: which
// frame, which head, which reprojection) and the draw on a renderer::Surface (window or
// headless; renderer/surface.h) or the OpenXR display (openxr_render_loop.h).
// Runs on the calling thread (GLFW wants the main thread) until quit, the window closes,
// SIGINT/SIGTERM or run.seconds. Never blocks on the robot, the camera or the disk: it only
// reads mailboxes and pose histories. Without a new camera frame it redraws the last one (or
// black with the HUD's "no signal") so the display keeps refreshing.
#pragma once

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_hooks.h"
#include "app/src/run/run_summary.h"
#include "core/result.h"

namespace periscope::app::run {

core::Result<RunSummary> runRenderLoop(RenderLoopParts& parts, const RunHooks& hooks);

}  // namespace periscope::app::run
