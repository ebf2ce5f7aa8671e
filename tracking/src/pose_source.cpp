// tracking/src/pose_source.cpp — picks the pose source backend the configuration names.
#include "tracking/pose_source.h"

namespace periscope::tracking {

namespace {

std::unique_ptr<PoseSource> syntheticSource(const PoseConfig& c) {
  SyntheticMotionOptions o;
  o.seed = static_cast<std::uint64_t>(c.synthetic_seed);
  o.fast_segments = c.synthetic_fast_segments;
  o.peak_speed_deg_s = c.synthetic_peak_speed_deg_s;
  o.dropouts = c.synthetic_dropouts;
  o.noise_deg = c.synthetic_noise_deg;
  return makeSyntheticPoseSource(o, c.synthetic_rate_hz);
}

}  // namespace

core::Result<std::unique_ptr<PoseSource>> openPoseSource(
    const PoseConfig& c, std::string* fallback_reason,
    std::shared_ptr<const HeadLocatorSlot> openxr_head) {
  if (c.source == PoseSourceKind::kOpenHmd) {
    auto opened = openOpenHmdPoseSource(c.openhmd_device_index, c.openhmd_device_name);
    const bool automatic = c.openhmd_device_index < 0 && c.openhmd_device_name.empty();
    if (opened || !automatic || !c.openhmd_fallback) return opened;
    if (fallback_reason) {
      *fallback_reason = opened.error().message +
                         "; using the synthetic head instead (pose.openhmd_fallback = false, or "
                         "--pose openhmd, makes this an error)";
    }
    return syntheticSource(c);
  }
  if (c.source == PoseSourceKind::kLog) {
    if (c.log_file.empty()) return core::Error{"pose.source = \"log\" needs pose.log_file"};
    auto log = readPoseLog(c.log_file);
    if (!log) return log.error();
    return makeLogPoseSource(std::move(*log), c.log_mode, core::msToNs(c.log_step_ms), c.log_loop,
                             c.log_file);
  }
  if (c.source == PoseSourceKind::kSynthetic) return syntheticSource(c);
  if (c.source == PoseSourceKind::kOpenXr) {
    if (!openxr_head)
      return core::Error{
          "pose.source = \"openxr\" needs display.mode = \"openxr\" (the head "
          "comes from the display's OpenXR session)"};
    return makeOpenXrPoseSource(std::move(openxr_head));
  }
  return core::Error{"pose.source: unknown source " + std::to_string(static_cast<int>(c.source))};
}

}  // namespace periscope::tracking
