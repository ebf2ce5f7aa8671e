// robotlink/src/pose_source.cpp — picks the pose source backend the configuration names.
#include "robotlink/pose_source.h"

namespace periscope::robotlink {

core::Result<std::unique_ptr<PoseSource>> openPoseSource(
    const PoseConfig& c, std::shared_ptr<const HeadLocatorSlot> openxr_head) {
  if (c.source == "openhmd")
    return openOpenHmdPoseSource(c.openhmd_device_index, c.openhmd_device_name);
  if (c.source == "log") {
    if (c.log_file.empty()) return core::Error{"pose.source = \"log\" needs pose.log_file"};
    auto log = readPoseLog(c.log_file);
    if (!log) return log.error();
    const auto mode = c.log_mode == "stepped" ? ReplayMode::kStepped : ReplayMode::kRealtime;
    return makeLogPoseSource(std::move(*log), mode, core::msToNs(c.log_step_ms), c.log_loop,
                             c.log_file);
  }
  if (c.source == "synthetic") {
    SyntheticMotionOptions o;
    o.seed = static_cast<std::uint64_t>(c.synthetic_seed);
    o.fast_segments = c.synthetic_fast_segments;
    o.peak_speed_deg_s = c.synthetic_peak_speed_deg_s;
    o.dropouts = c.synthetic_dropouts;
    o.noise_deg = c.synthetic_noise_deg;
    return makeSyntheticPoseSource(o, c.synthetic_rate_hz);
  }
  if (c.source == "openxr") {
    if (!openxr_head)
      return core::Error{
          "pose.source = \"openxr\" needs display.mode = \"openxr\" (the head "
          "comes from the display's OpenXR session)"};
    return makeOpenXrPoseSource(std::move(openxr_head));
  }
  return core::Error{"pose.source: unknown source '" + c.source + "'"};
}

}  // namespace periscope::robotlink
