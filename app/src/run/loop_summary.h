// app/src/run/loop_summary.h — what both display paths record the same way: each frame's stage
// times, and the run's summary once the loop ends.
#pragma once

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_summary.h"
#include "core/clock.h"
#include "renderer/frame_timing.h"
#include "teleop/frame_record.h"
#include "teleop/robot_loop.h"
#include "teleop/view_solver.h"

namespace periscope::app::run {

// The frame's CPU and GPU stage times (upload_ms, draw_ms, gpu_ms) into its record.
void recordStageTimes(teleop::FrameRecord& rec, const renderer::FrameTiming& timing);
// The summary of a render loop's frames (both display paths).
RunSummary summarizeRun(const RenderLoopParts& parts, const RunStatsCollector& stats,
                        core::TimestampNs start_ns, const teleop::ViewSolver& solver,
                        const teleop::RobotLoopStatus& robot);

}  // namespace periscope::app::run
