// teleop/status_text.h — the HUD's status lines (the display loop's), rebuilt at 5 Hz, not
// per frame: formatting allocates, and the operator cannot read faster anyway.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/clock.h"
#include "core/stereo_source.h"
#include "teleop/robot_loop.h"

namespace periscope::teleop {

class StatusText {
 public:
  static constexpr std::size_t kMaxLines = 10;  // 7 always, NETWORK, UNSAFE LIMITS, TELEMETRY
  // True when the lines are due again (200 ms since the last time); stamps `now_ns` then.
  bool due(core::TimestampNs now_ns);
  // Sets line `i` (< kMaxLines); publish(n) makes lines 0..n-1 the ones shown.
  std::string& line(std::size_t i) { return lines_[i]; }
  void publish(std::size_t n);
  std::span<const std::string_view> shown() const { return {views_.data(), shown_}; }
  core::TimestampNs lastNs() const { return last_ns_; }
  core::TimestampNs previousNs() const { return previous_ns_; }  // 0: the first time

 private:
  std::array<std::string, kMaxLines> lines_;
  std::array<std::string_view, kMaxLines> views_;
  std::size_t shown_ = 0;
  core::TimestampNs last_ns_ = 0, previous_ns_ = 0;
};

// Lines the HUD draws in red start with this.
inline constexpr std::string_view kAlertPrefix = "!! ";
// With safety.allow_unsafe_limits and limits beyond the arm: "!! UNSAFE LIMITS: ..." for the
// whole run; "" otherwise.
std::string unsafeLimitsLine(const std::vector<std::string>& unlocked_limits);
// "ARM: engaged, tracking (cond 3)"; after a video stall "ARM: HELD: VIDEO STALLED ...".
std::string robotLine(const RobotLoopStatus& s);
// The summary's arm line without its prefix: "toggle (E)" or "hold-to-run, 3 enable releases",
// and ", 1 video stall (disengaged)" when any, ", disengaged by: video stalled" at exit.
std::string armSummaryLine(const RobotLoopStatus& s);
// "CAMERA: <name> <state> (<reason>)".
std::string cameraLine(const core::StereoSource& camera);
// "LATENCY: glass-to-glass 41.0 ms, motion-to-photon 12.3 ms" (n/a where unknown).
std::string latencyLine(core::TimestampNs display_ns, std::optional<core::TimestampNs> capture_ns,
                        std::optional<core::TimestampNs> head_sample_ns);
// "POSE: <source>, [<rate> Hz, ]last sample 3 ms ago" or "..., no samples yet".
std::string poseLine(const std::string& source, const RobotLoopStatus& s, core::TimestampNs now_ns,
                     std::optional<double> rate_hz);

}  // namespace periscope::teleop
