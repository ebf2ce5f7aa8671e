// audio/supervisor.h — keeps the passthrough running: opens it, watches it, retries on failure.
//
// Owns one thread. A missing device, a failed open, a stream PortAudio reports stopped, or a
// stream whose callbacks stall for stall_timeout_ms (a vanished USB device, a JACK server that
// went away) is logged with the reason when it first happens, then at most once a minute while
// it lasts (audio/src/failure_reports.h), and retried every audio.retry_period_ms by
// re-initialising PortAudio once (which rescans the devices; ALSA's and JACK's own chatter goes to
// the debug log, not the terminal). It never throws or aborts, so the rest of `periscope run`
// carries on without sound. Every audio.status_period_ms it pushes an AudioStatusRecord to
// `telemetry` (if given; it must outlive the supervisor).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "audio/audio_config.h"
#include "audio/passthrough.h"
#include "core/telemetry.h"

namespace periscope::audio {

struct SupervisorState {
  bool running = false;  // a passthrough is open and delivering
  std::uint64_t open_attempts = 0;
  std::uint64_t failures = 0;               // failed opens + lost streams
  std::string last_error;                   // empty while running without trouble
  std::optional<PassthroughStatus> status;  // of the running passthrough
};

class AudioSupervisor {
 public:
  // The clock that times repeated failure reports (audio/src/failure_reports.h); tests pass a fake
  // one to see a minute go by at once. Called on the supervisor's thread.
  using ReportClock = std::function<core::TimestampNs()>;
  // Starts the thread at once; it returns immediately whether or not a device is there.
  AudioSupervisor(const AudioConfig& config, core::TelemetryStream* telemetry,
                  int stall_timeout_ms = 1000, ReportClock report_clock = {});
  // audio.input = "network": each (re)open takes a fresh input from `input_factory` and runs
  // it through openStreamPassthrough() instead of opening audio.input_device.
  AudioSupervisor(const AudioConfig& config, core::StreamInputFactory input_factory,
                  core::TelemetryStream* telemetry, int stall_timeout_ms = 1000);
  // Stops the thread and closes the streams; waits at most ~3 s (a close stuck in PortAudio
  // after a JACK server died is left to finish on its own).
  ~AudioSupervisor();
  AudioSupervisor(const AudioSupervisor&) = delete;
  AudioSupervisor& operator=(const AudioSupervisor&) = delete;

  SupervisorState state() const;
  // A round trip measured elsewhere (e.g. --measure-latency) to report in audio.csv.
  void setMeasuredLatencyMs(double latency_ms);

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;  // shared with the thread, which may outlive a stuck close
};

}  // namespace periscope::audio
