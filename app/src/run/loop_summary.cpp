// app/src/run/loop_summary.cpp — a frame's stage times and the run's summary, for both display
// paths.
#include "app/src/run/loop_summary.h"

#include "app/src/run/status_text.h"
#include "core/clock.h"
#include "teleop/view_solver.h"

namespace periscope::app::run {

void recordStageTimes(teleop::FrameRecord& rec, const renderer::FrameTiming& timing) {
  rec.upload_ms = timing.upload_ms;
  rec.draw_ms = timing.draw_ms;
  rec.gpu_ms = timing.gpu_ms;
}

RunSummary summarizeRun(const RenderLoopParts& parts, const RunStatsCollector& stats,
                        core::TimestampNs start_ns, const teleop::ViewSolver& solver,
                        const teleop::RobotLoopStatus& robot) {
  RunSummary summary;
  summary.frames = stats.frames();
  summary.seconds = core::nsToS(core::Clock::nowNs() - start_ns);
  summary.missed_vsyncs = stats.missedVsyncs();
  summary.camera_frames_shown = solver.framesShown();
  summary.targets_sent = robot.targets_sent;
  summary.arm_status = armSummaryLine(robot);
  summary.video_stalls = robot.video_stalls;
  summary.reprojected_frames = solver.reprojectedFrames();
  summary.frames_without_capture_pose = solver.framesWithoutCapturePose();
  summary.view_status = viewStatusLine(
      summary.reprojected_frames, summary.frames_without_capture_pose, parts.link.hasFeedback());
  summary.stages = stats.distributions();
  summary.audio_status = audioLine(parts.audio);
  summary.pose_status =
      poseStatusLine(parts.robot_loop.poseSourceName(), robot.head_samples, summary.seconds,
                     robot.head_samples > 0 ? core::Clock::nowNs() - robot.last_head_ns : -1);
  return summary;
}

}  // namespace periscope::app::run
