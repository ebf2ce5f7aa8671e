// app/src/run/status_text.cpp — the HUD's status lines.
#include "app/src/run/status_text.h"

#include <fmt/format.h>

#include "audio/supervisor.h"

namespace periscope::app::run {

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

std::string robotLine(const teleop::RobotLoopStatus& s) {
  if (s.emergency_stop) return "ARM: EMERGENCY STOP (X releases, then E engages)";
  if (!s.engaged) return "ARM: disengaged, holding (E engages)";
  if (s.hold) {
    return fmt::format("ARM: engaged, HOLD: {}", robotlink::holdReasonName(s.hold_reason));
  }
  return fmt::format("ARM: engaged, tracking (cond {:.0f})", s.condition_number);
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

std::string poseLine(const std::string& source, const teleop::RobotLoopStatus& s,
                     core::TimestampNs now_ns, std::optional<double> rate_hz) {
  if (s.head_samples == 0) return "POSE: " + source + ", no samples yet";
  const std::string rate = rate_hz ? fmt::format("{:.0f} Hz, ", *rate_hz) : std::string();
  return fmt::format("POSE: {}, {}last sample {:.0f} ms ago", source, rate,
                     core::nsToMs(now_ns - s.last_head_ns));
}

}  // namespace periscope::app::run
