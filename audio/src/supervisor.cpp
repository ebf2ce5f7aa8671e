// audio/supervisor.cpp — the open/watch/retry thread around the passthrough.
#include "audio/supervisor.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "audio/audio_telemetry.h"
#include "audio/src/failure_reports.h"

namespace periscope::audio {

struct AudioSupervisor::Impl {
  AudioConfig config;
  core::StreamInputFactory input_factory;  // empty: audio.input_device
  std::atomic<core::TelemetryStream*> telemetry{nullptr};
  int stall_timeout_ms;
  std::atomic<double> measured_latency_ms{-1.0};

  mutable std::mutex mutex;  // guards state, stop; never taken by an audio callback
  std::condition_variable wake;
  bool stop = false;
  bool finished = false;  // run() returned
  SupervisorState state;
  std::thread thread;

  // Sleeps up to `ms`; returns false if a stop was requested.
  bool waitMs(int ms) {
    std::unique_lock lock(mutex);
    return !wake.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop; });
  }

  // The same failure is logged when it first happens, then at most once a minute (a missing
  // device fails every retry period for as long as it is missing). report_clock: see the header.
  AudioSupervisor::ReportClock report_clock;
  FailureReports reports;

  void fail(const std::string& why) {
    std::lock_guard lock(mutex);
    ++state.failures;
    state.running = false;
    state.status.reset();
    if (auto line = reports.onFailure(why, report_clock(), config.retry_period_ms))
      spdlog::warn("audio: {}", *line);
    state.last_error = why;
  }

  void publish(const PassthroughStatus& st) {
    {
      std::lock_guard lock(mutex);
      state.running = true;
      state.status = st;
      state.last_error.clear();
      reports.onRecovered();
    }
    core::TelemetryStream* out = telemetry.load();
    if (!out) return;
    AudioStatusRecord r;
    r.time_ns = core::Clock::nowNs();
    r.fill_frames = st.fill_frames;
    r.ratio = st.ratio;
    r.underrun_count = st.underrun_count;
    r.overrun_count = st.overrun_count;
    const double measured = measured_latency_ms.load(std::memory_order_relaxed);
    r.configured_buffering_ms = st.buffering_latency_ms;
    if (measured >= 0) r.measured_latency_ms = measured;
    if (st.stream) {
      r.stream_playing = st.stream->state == core::StreamInputState::kPlaying;
      r.stream_stalled = st.stream->state == core::StreamInputState::kStalled;
      r.stream_lost_count = st.stream->packets_lost;
      if (st.stream->network_delay_ms >= 0) r.stream_delay_ms = st.stream->network_delay_ms;
    }
    r.peak_left_db = st.meters.peak_left_db;
    r.peak_right_db = st.meters.peak_right_db;
    out->pushRecord(r);
  }

  core::Result<std::unique_ptr<Passthrough>> open() {
    if (!input_factory) return openPassthrough(config);
    auto input = input_factory();
    if (!input) return input.error();
    return openStreamPassthrough(config, std::move(*input));
  }

  void runAndMarkFinished() {
    run();
    std::lock_guard lock(mutex);
    finished = true;
    wake.notify_all();
  }

  void run() {
    for (;;) {
      {
        std::lock_guard lock(mutex);
        if (stop) return;
        ++state.open_attempts;
      }
      auto opened = open();
      if (!opened) {
        fail(opened.error().message);
        if (!waitMs(config.retry_period_ms)) return;
        continue;
      }
      std::unique_ptr<Passthrough> p = std::move(*opened);
      {
        const PassthroughStatus st = p->status();
        spdlog::info("audio: {}", st.description);
        const LatencyChoice& l = st.latency;
        if (l.stepped_up || !l.clean)
          spdlog::warn("audio: latency: {}", l.summary);
        else
          spdlog::info("audio: latency: {} (probe {:.0f} ms)", l.summary, l.probe_ms);
      }
      const core::TimestampNs started_ns = core::Clock::nowNs();
      for (;;) {
        if (!waitMs(config.status_period_ms)) return;
        const PassthroughStatus st = p->status();
        const core::TimestampNs now = core::Clock::nowNs();
        const core::TimestampNs last = st.callback_count > 0 ? st.last_callback_ns : started_ns;
        if (!p->active()) {
          fail("the audio stream stopped (" + st.description + ")");
          break;
        }
        if (now - last > core::msToNs(stall_timeout_ms)) {
          fail("no audio callbacks for " + std::to_string(stall_timeout_ms) +
               " ms; the device vanished? (" + st.description + ")");
          break;
        }
        publish(st);
      }
      p.reset();
      if (!waitMs(config.retry_period_ms)) return;
    }
  }
};

AudioSupervisor::AudioSupervisor(const AudioConfig& config, core::TelemetryStream* telemetry,
                                 int stall_timeout_ms, ReportClock report_clock)
    : impl_(std::make_shared<Impl>()) {
  impl_->config = config;
  impl_->report_clock = report_clock ? std::move(report_clock) : ReportClock(&core::Clock::nowNs);
  impl_->telemetry = telemetry;
  impl_->stall_timeout_ms = stall_timeout_ms;
  // The thread holds its own reference: see the destructor.
  impl_->thread = std::thread([impl = impl_] { impl->runAndMarkFinished(); });
}

AudioSupervisor::~AudioSupervisor() {
  std::unique_lock lock(impl_->mutex);
  impl_->stop = true;
  impl_->wake.notify_all();
  // PortAudio 19.6 can block for minutes closing a JACK stream whose server died (it waits for
  // a process thread that no longer exists). Never let that hold up the program's exit: give the
  // thread a few seconds, then leave it to finish (or die with the process) on its own.
  if (impl_->wake.wait_for(lock, std::chrono::seconds(3), [this] { return impl_->finished; })) {
    lock.unlock();
    impl_->thread.join();
  } else {
    spdlog::warn("audio: the audio device is still closing; not waiting for it");
    lock.unlock();
    impl_->telemetry = nullptr;  // the stream may be gone when the thread next looks
    impl_->thread.detach();
  }
}

AudioSupervisor::AudioSupervisor(const AudioConfig& config, core::StreamInputFactory input_factory,
                                 core::TelemetryStream* telemetry, int stall_timeout_ms)
    : impl_(std::make_shared<Impl>()) {
  impl_->config = config;
  impl_->input_factory = std::move(input_factory);
  impl_->report_clock = ReportClock(&core::Clock::nowNs);
  impl_->telemetry = telemetry;
  impl_->stall_timeout_ms = stall_timeout_ms;
  impl_->thread = std::thread([impl = impl_] { impl->runAndMarkFinished(); });
}

SupervisorState AudioSupervisor::state() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->state;
}

void AudioSupervisor::setMeasuredLatencyMs(double latency_ms) {
  impl_->measured_latency_ms.store(latency_ms, std::memory_order_relaxed);
}

}  // namespace periscope::audio
