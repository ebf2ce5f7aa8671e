// app/src/run/run_summary.h — what `periscope run` reports at exit: per-stage latency
// distributions and the two end-to-end figures.
//
// Motion-to-photon (rotation): the head sample behind a frame's view -> that frame's swap (+
// the display latency). With reprojection the view reflects the newest head sample, so this is
// the rotation latency the operator feels. Glass-to-glass: the shown camera frame's capture ->
// swap. Software-added: the frame entering the mailbox -> swap.
#pragma once

#include <string>
#include <vector>

#include "analysis/latency_stats.h"
#include "teleop/frame_record.h"

namespace periscope::app::run {

// Collects samples on the render thread; reserve() up front so recording never allocates.
class RunStatsCollector {
 public:
  explicit RunStatsCollector(std::size_t reserve_frames = 1 << 16);
  void add(const teleop::FrameRecord& r, core::DurationNs display_latency_ns);
  std::size_t frames() const { return frames_; }

  std::vector<analysis::Distribution> distributions() const;
  std::int64_t missedVsyncs() const { return missed_; }

 private:
  std::vector<double> upload_ms_, draw_ms_, gpu_ms_, frame_ms_, mtp_ms_, g2g_ms_, sw_ms_;
  core::TimestampNs last_swap_ns_ = 0;
  std::size_t frames_ = 0;
  std::int64_t missed_ = 0;
};

struct RunSummary {
  std::size_t frames = 0;
  double seconds = 0;
  std::int64_t missed_vsyncs = 0;
  std::uint64_t camera_frames_shown = 0;  // distinct camera frames displayed
  std::uint64_t mailbox_dropped = 0;      // camera frames replaced before being taken
  std::uint64_t targets_sent = 0;        // handed to the link (the link's status says what it sent)
  std::uint64_t reprojected_frames = 0;  // camera frames shown with reprojection on
  std::uint64_t frames_without_capture_pose = 0;  // of those, shown as captured (no arm pose)
  std::vector<analysis::Distribution> stages;
  // One line each, without a prefix (text() adds "robot:", "camera:", ...). Empty: not shown.
  std::string robot_status, camera_status, view_status, pose_status, audio_status, output_status;
  std::string text() const;  // the table printed at exit; "-" where a stage has no samples
};

// "reprojection on, 12 of 300 frames had no camera pose at capture ..." (the summary's view
// line); `link_reports_pose` false adds that the robot link reports no arm pose at all.
std::string viewStatusLine(std::uint64_t reprojected_frames,
                           std::uint64_t frames_without_capture_pose, bool link_reports_pose);

// "synthetic: seed 7: 5000 samples (500 /s), last 2 ms ago" (`age_ns` < 0 or no samples: none).
std::string poseStatusLine(const std::string& source, std::uint64_t samples, double seconds,
                           core::DurationNs age_ns);

}  // namespace periscope::app::run
