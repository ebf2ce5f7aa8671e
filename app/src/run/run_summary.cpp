// app/src/run/run_summary.cpp — latency samples -> percentile table.
#include "app/src/run/run_summary.h"

#include <fmt/format.h>

namespace periscope::app::run {

RunStatsCollector::RunStatsCollector(std::size_t reserve_frames) {
  for (auto* v : {&upload_ms_, &draw_ms_, &gpu_ms_, &frame_ms_, &mtp_ms_, &g2g_ms_, &sw_ms_})
    v->reserve(reserve_frames);
}

void RunStatsCollector::add(const teleop::FrameRecord& r, core::DurationNs display_latency_ns) {
  ++frames_;
  if (r.missed_vsync) ++missed_;
  // Past the reserve the samples stop (no allocation on the render thread); counts go on.
  if (upload_ms_.size() == upload_ms_.capacity()) return;
  const core::TimestampNs photons_ns = r.swap_ns + display_latency_ns;
  upload_ms_.push_back(r.upload_ms);
  draw_ms_.push_back(r.draw_ms);
  if (r.gpu_ms >= 0) gpu_ms_.push_back(r.gpu_ms);
  if (last_swap_ns_ != 0) frame_ms_.push_back(core::nsToMs(r.swap_ns - last_swap_ns_));
  last_swap_ns_ = r.swap_ns;
  if (r.pose_sample_ns != 0) mtp_ms_.push_back(core::nsToMs(photons_ns - r.pose_sample_ns));
  if (r.capture_ns != 0) g2g_ms_.push_back(core::nsToMs(photons_ns - r.capture_ns));
  if (r.publish_ns != 0) sw_ms_.push_back(core::nsToMs(r.swap_ns - r.publish_ns));
}

std::vector<analysis::Distribution> RunStatsCollector::distributions() const {
  return {
      analysis::makeDistribution("upload (CPU)", "ms", upload_ms_),
      analysis::makeDistribution("draw submit (CPU)", "ms", draw_ms_),
      analysis::makeDistribution("GPU pass", "ms", gpu_ms_),
      analysis::makeDistribution("frame time", "ms", frame_ms_),
      analysis::makeDistribution("motion-to-photon (rotation)", "ms", mtp_ms_),
      analysis::makeDistribution("glass-to-glass", "ms", g2g_ms_),
      analysis::makeDistribution("software-added (mailbox -> swap)", "ms", sw_ms_),
  };
}

std::string viewStatusLine(std::uint64_t reprojected_frames,
                           std::uint64_t frames_without_capture_pose, bool link_reports_pose) {
  if (reprojected_frames == 0) return "reprojection off";
  if (frames_without_capture_pose == 0)
    return fmt::format("reprojection on, {} frames, each from the camera pose at capture",
                       reprojected_frames);
  std::string s = fmt::format(
      "reprojection on, {} of {} frames had no camera pose at capture and were shown as captured",
      frames_without_capture_pose, reprojected_frames);
  if (!link_reports_pose)
    s += " (the robot link reports no arm pose: the controller's TCPconnection.mod is an older "
         "one whose acks carry none; the current module and EGM report it)";
  return s;
}

std::string poseStatusLine(const std::string& source, std::uint64_t samples, double seconds,
                           core::DurationNs age_ns) {
  if (samples == 0) return source + ": no samples";
  std::string s = fmt::format("{}: {} samples", source, samples);
  if (seconds > 0) s += fmt::format(" ({:.0f} /s)", double(samples) / seconds);
  if (age_ns >= 0) s += fmt::format(", last {:.0f} ms ago", core::nsToMs(age_ns));
  return s;
}

std::string RunSummary::text() const {
  std::string s = fmt::format(
      "periscope run: {} frames in {:.1f} s ({}), {} missed vsyncs, {} camera frames shown, {} "
      "dropped in the mailbox\n",
      frames, seconds,
      seconds > 0 && frames > 0 ? fmt::format("{:.1f} fps", double(frames) / seconds)
                                : std::string("no frames"),
      missed_vsyncs, camera_frames_shown, mailbox_dropped);
  s += fmt::format("  {:<34} {:>9} {:>9} {:>9} {:>9} {:>7}\n", "stage (ms)", "p50", "p95", "p99",
                   "max", "n");
  for (const auto& d : stages) {
    if (d.samples.empty()) {
      s += fmt::format("  {:<34} {:>9} {:>9} {:>9} {:>9} {:>7}  no samples\n", d.name, "-", "-",
                       "-", "-", 0);
      continue;
    }
    s += fmt::format("  {:<34} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>7}\n", d.name, d.p50, d.p95,
                     d.p99, d.max, d.samples.size());
  }
  const auto line = [&s](const char* prefix, const std::string& text) {
    if (!text.empty()) s += fmt::format("  {:<8}{}\n", prefix, text);
  };
  line("robot:", robot_status);
  line("camera:", camera_status);
  line("view:", view_status);
  line("pose:", pose_status);
  line("audio:", audio_status);
  line("output:", output_status);
  return s;
}

}  // namespace periscope::app::run
