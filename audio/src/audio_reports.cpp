// audio/src/audio_reports.cpp — round trip over a loopback, report lines, the watched passthrough.
#include "audio/audio_reports.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <ostream>

#include "audio/jack_patch.h"
#include "core/clock.h"
#include "core/stop_signal.h"

namespace periscope::audio {

core::Result<RoundTripReport> measureRoundTripLooped(const AudioConfig& c, bool jack_loopback) {
  RoundTripOptions opt;
  std::unique_ptr<JackPatchbay> patch;
  if (jack_loopback) {
    auto p = JackPatchbay::open(c.jack_client_name + "_patch");
    if (!p) return p.error();
    patch = std::move(*p);
    opt.after_start = [&] { return patch->loopPortAudioClient(c.jack_client_name); };
  }
  return measureRoundTrip(c, opt);
}

std::string formatRoundTrip(const RoundTripReport& r) {
  char text[512];
  std::snprintf(text, sizeof text,
                "round trip: %.3f ms (%.2f frames at %.0f Hz, %d frames per callback)\n"
                "left:  %.2f frames, peak %.3f, peak/sidelobe %.1f\n"
                "right: %.2f frames, peak %.3f, peak/sidelobe %.1f\n"
                "channels: %s\n",
                r.delayMs(), r.left.delay_frames, r.sample_rate_hz, r.frames_per_callback,
                r.left.delay_frames, r.left.peak, r.left.peak_to_sidelobe, r.right.delay_frames,
                r.right.peak, r.right.peak_to_sidelobe,
                r.channelsMapped() ? "left on left, right on right"
                                   : "NOT mapped left->left (swapped or mixed)");
  return text;
}

std::string formatWavProcess(const WavProcessReport& r, const std::string& out_path) {
  char text[128];
  std::snprintf(text, sizeof text, "%zu frames at %.0f Hz -> ", r.frames, r.sample_rate_hz);
  char tail[96];
  std::snprintf(tail, sizeof tail, " (last block peak %.1f / %.1f dBFS)",
                r.final_meters.peak_left_db, r.final_meters.peak_right_db);
  return text + out_path + tail;
}

std::string formatLatencyChoice(const PassthroughStatus& s) {
  const LatencyChoice& l = s.latency;
  char text[192];
  int n = std::snprintf(text, sizeof text, "latency: device %.2f ms%s", l.device_latency_ms,
                        l.device_auto ? " (auto)" : "");
  if (s.split && n > 0 && n < static_cast<int>(sizeof text))
    std::snprintf(text + n, sizeof text - static_cast<std::size_t>(n),
                  ", bridge target %.2f ms%s%s", l.bridge_target_ms, l.bridge_auto ? " (auto)" : "",
                  l.stepped_up ? " (stepped up)" : "");
  return std::string(text) + "; " + l.summary;
}

std::string formatPassthroughStatus(const PassthroughStatus& s) {
  char text[256];
  std::snprintf(text, sizeof text,
                "audio: peak %.1f/%.1f dBFS, fill %.0f, ratio %.6f, underruns %llu, overruns %llu, "
                "configured buffering %.2f ms",
                s.meters.peak_left_db, s.meters.peak_right_db, s.fill_frames, s.ratio,
                static_cast<unsigned long long>(s.underrun_count),
                static_cast<unsigned long long>(s.overrun_count), s.buffering_latency_ms);
  return text;
}

void watchPassthrough(const AudioSupervisor& supervisor, double seconds, std::ostream& out,
                      const std::function<void(const std::string&)>& log) {
  const core::TimestampNs end_ns =
      seconds > 0 ? core::Clock::nowNs() + core::sToNs(seconds) : INT64_MAX;
  core::TimestampNs next_print = core::Clock::nowNs() + core::kNsPerS;
  bool said_latency = false;  // the chosen latency, once, when the passthrough first runs
  while (!core::stopRequested() && core::Clock::nowNs() < end_ns) {
    core::Clock::sleepUntilNs(std::min(next_print, end_ns));
    if (core::Clock::nowNs() < next_print) continue;
    next_print += core::kNsPerS;
    const auto st = supervisor.state();
    if (!st.status) continue;
    if (!said_latency) {
      out << formatLatencyChoice(*st.status) << std::endl;
      said_latency = true;
    }
    if (log) log(formatPassthroughStatus(*st.status));
  }
}

}  // namespace periscope::audio
