// app/src/run/loop_summary.cpp — the run's summary from the display loop's frames; the sound's
// status line.
#include "app/src/run/loop_summary.h"

#include <fmt/format.h>

#include "audio/supervisor.h"
#include "core/clock.h"
#include "teleop/status_text.h"

namespace periscope::app::run {

RunSummary summarizeRun(const RenderLoopParts& parts, const RunStatsCollector& stats,
                        const teleop::DisplayLoopResult& loop) {
  const teleop::RobotLoopStatus& robot = loop.robot;
  RunSummary summary;
  summary.frames = stats.frames();
  summary.seconds = loop.seconds;
  summary.missed_vsyncs = stats.missedVsyncs();
  summary.camera_frames_shown = loop.camera_frames_shown;
  summary.targets_sent = robot.targets_sent;
  summary.arm_status = teleop::armSummaryLine(robot);
  summary.video_stalls = robot.video_stalls;
  summary.reprojected_frames = loop.reprojected_frames;
  summary.frames_without_capture_pose = loop.frames_without_capture_pose;
  summary.view_status = viewStatusLine(
      summary.reprojected_frames, summary.frames_without_capture_pose, parts.link.hasFeedback());
  summary.stages = stats.distributions();
  summary.audio_status = audioLine(parts.audio);
  summary.pose_status =
      poseStatusLine(parts.robot_loop.poseSourceName(), robot.head_samples, summary.seconds,
                     robot.head_samples > 0 ? core::Clock::nowNs() - robot.last_head_ns : -1);
  return summary;
}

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
    line += fmt::format(", network {}", core::streamInputStateName(net->state));
    if (net->state == core::StreamInputState::kStalled) line += " (silence)";
    line += fmt::format(", {} lost", net->packets_lost);
    if (net->network_delay_ms >= 0) line += fmt::format(", delay {:.1f} ms", net->network_delay_ms);
  }
  return line;
}

}  // namespace periscope::app::run
