// teleop/src/status_text.cpp — the HUD's status lines.
#include "teleop/status_text.h"

#include <fmt/format.h>

namespace periscope::teleop {

bool StatusText::due(core::TimestampNs now_ns) {
  if (last_ns_ != 0 && now_ns - last_ns_ < 200 * core::kNsPerMs) return false;
  previous_ns_ = last_ns_;
  last_ns_ = now_ns;
  return true;
}

void StatusText::publish(std::size_t n) {
  shown_ = std::min(n, kMaxLines);
  for (std::size_t i = 0; i < shown_; ++i) views_[i] = lines_[i];
}

std::string unsafeLimitsLine(const std::vector<std::string>& unlocked_limits) {
  if (unlocked_limits.empty()) return "";
  std::string out = std::string(kAlertPrefix) + "UNSAFE LIMITS (safety.allow_unsafe_limits):";
  for (const auto& l : unlocked_limits) out += " " + l.substr(0, l.find(": ")) + ";";
  return out;
}

std::string robotLine(const RobotLoopStatus& s) {
  const bool hold_to_run = s.enable_mode == EnableMode::kHoldToRun;
  const char* engage = hold_to_run ? "hold the enable" : "E engages";
  if (s.emergency_stop)
    return fmt::format("ARM: EMERGENCY STOP (X releases, then {})",
                       hold_to_run ? "hold the enable" : "E engages");
  if (!s.engaged && s.disengaged_by == robotlink::HoldReason::kVideoStall)
    return fmt::format(
        "ARM: HELD: VIDEO STALLED (newest frame {:.0f} ms old); re-engage ({}) once you can see",
        s.video_age_ms, hold_to_run ? "release and hold the enable" : "E");
  if (!s.engaged) return fmt::format("ARM: disengaged, holding ({})", engage);
  if (s.hold) {
    return fmt::format("ARM: engaged, HOLD: {}", robotlink::holdReasonName(s.hold_reason));
  }
  return fmt::format("ARM: engaged, tracking (cond {:.0f})", s.condition_number);
}

std::string armSummaryLine(const RobotLoopStatus& s) {
  std::string line = s.enable_mode == EnableMode::kHoldToRun
                         ? fmt::format("hold-to-run, {} enable releases", s.enable_releases)
                         : std::string("toggle (E)");
  if (s.video_stalls > 0) line += fmt::format(", {} video stalls (disengaged)", s.video_stalls);
  if (!s.engaged && s.disengaged_by != robotlink::HoldReason::kNone)
    line += fmt::format(", disengaged by: {}", robotlink::holdReasonName(s.disengaged_by));
  return line;
}

std::string cameraLine(const core::StereoSource& camera) {
  const core::SourceStatus cs = camera.status();
  return fmt::format("CAMERA: {} {}{}", camera.name(), core::sourceStateName(cs.state),
                     cs.reason.empty() ? "" : " (" + cs.reason + ")");
}

std::string latencyLine(core::TimestampNs display_ns, std::optional<core::TimestampNs> capture_ns,
                        std::optional<core::TimestampNs> head_sample_ns) {
  const auto ms = [display_ns](std::optional<core::TimestampNs> t) {
    return t ? fmt::format("{:.1f} ms", core::nsToMs(display_ns - *t)) : std::string("n/a");
  };
  return fmt::format("LATENCY: glass-to-glass {}, motion-to-photon {}", ms(capture_ns),
                     ms(head_sample_ns));
}

std::string poseLine(const std::string& source, const RobotLoopStatus& s, core::TimestampNs now_ns,
                     std::optional<double> rate_hz) {
  if (s.head_samples == 0) return "POSE: " + source + ", no samples yet";
  const std::string rate = rate_hz ? fmt::format("{:.0f} Hz, ", *rate_hz) : std::string();
  return fmt::format("POSE: {}, {}last sample {:.0f} ms ago", source, rate,
                     core::nsToMs(now_ns - s.last_head_ns));
}

}  // namespace periscope::teleop
