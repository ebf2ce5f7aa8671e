// app/src/run/openxr_render_loop.h — the render thread of `periscope run` with display.mode =
// "openxr": paced by xrWaitFrame, each eye rendered undistorted (the runtime does the lens)
// from the newest camera frame, rotated by the same reprojection as the monitor path into the
// eye's predicted view, and submitted as a projection layer (docs/openxr.md).
//
// The session's life-cycle runs here: frames only while the runtime has the session running;
// EXITING ends the run; LOSS_PENDING or a failing runtime ends it with an error. Either way the
// caller's orderly shutdown holds the arm.
#pragma once

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_hooks.h"
#include "app/src/run/run_summary.h"
#include "core/result.h"

namespace periscope::app::run {

// Errors: one line with the OpenXR call and the loader's or runtime's reason.
core::Result<RunSummary> runOpenXrRenderLoop(RenderLoopParts& parts, const RunHooks& hooks);

}  // namespace periscope::app::run
