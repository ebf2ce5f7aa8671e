// audio/supervisor.cpp — the open/watch/retry thread around the passthrough.
#include "audio/supervisor.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "audio/audio_telemetry.h"

namespace periscope::audio {

struct AudioSupervisor::Impl {
  AudioConfig config;
  core::TelemetryStream* telemetry;
  int stall_timeout_ms;
  std::atomic<double> measured_latency_ms{-1.0};

  mutable std::mutex mutex;  // guards state, stop; never taken by an audio callback
  std::condition_variable wake;
  bool stop = false;
  SupervisorState state;
  std::thread thread;

  // Sleeps up to `ms`; returns false if a stop was requested.
  bool waitMs(int ms) {
    std::unique_lock lock(mutex);
    return !wake.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop; });
  }

  void fail(const std::string& why) {
    std::lock_guard lock(mutex);
    ++state.failures;
    state.running = false;
    state.status.reset();
    if (why != state.last_error)
      spdlog::warn("audio: {} (retrying every {} ms; continuing without sound)", why,
                   config.retry_period_ms);
    state.last_error = why;
  }

  void publish(const PassthroughStatus& st) {
    {
      std::lock_guard lock(mutex);
      state.running = true;
      state.status = st;
      state.last_error.clear();
    }
    if (!telemetry) return;
    AudioStatusRecord r;
    r.time_ns = core::Clock::nowNs();
    r.fill_frames = st.fill_frames;
    r.ratio = st.ratio;
    r.underrun_count = st.underrun_count;
    r.overrun_count = st.overrun_count;
    const double measured = measured_latency_ms.load(std::memory_order_relaxed);
    r.latency_ms = measured >= 0 ? measured : st.buffering_latency_ms;
    r.peak_left_db = st.meters.peak_left_db;
    r.peak_right_db = st.meters.peak_right_db;
    telemetry->pushRecord(r);
  }

  void run() {
    for (;;) {
      {
        std::lock_guard lock(mutex);
        if (stop) return;
        ++state.open_attempts;
      }
      auto opened = openPassthrough(config);
      if (!opened) {
        fail(opened.error().message);
        if (!waitMs(config.retry_period_ms)) return;
        continue;
      }
      std::unique_ptr<Passthrough> p = std::move(*opened);
      spdlog::info("audio: {}", p->status().description);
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
                                 int stall_timeout_ms)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->telemetry = telemetry;
  impl_->stall_timeout_ms = stall_timeout_ms;
  impl_->thread = std::thread([this] { impl_->run(); });
}

AudioSupervisor::~AudioSupervisor() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->wake.notify_all();
  impl_->thread.join();
}

SupervisorState AudioSupervisor::state() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->state;
}

void AudioSupervisor::setMeasuredLatencyMs(double latency_ms) {
  impl_->measured_latency_ms.store(latency_ms, std::memory_order_relaxed);
}

}  // namespace periscope::audio
