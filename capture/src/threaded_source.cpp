// capture/src/threaded_source.cpp — capture loop: open, read, publish; on failure report no
// signal and reopen with doubling backoff.
#include "capture/src/threaded_source.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <thread>

namespace periscope::capture {

namespace detail {

bool Backend::sleepUntilOrStop(core::TimestampNs deadline_ns) const {
  constexpr core::DurationNs kStepNs = 20 * core::kNsPerMs;
  for (;;) {
    if (stopAsked()) return false;
    const core::TimestampNs now = core::Clock::nowNs();
    if (now >= deadline_ns) return true;
    core::Clock::sleepUntilNs(std::min(deadline_ns, now + kStepNs));
  }
}

ThreadedSource::ThreadedSource(std::string name, std::unique_ptr<Backend> backend,
                               RetryPolicy retry)
    : name_(std::move(name)), backend_(std::move(backend)), retry_(retry) {
  backend_->bindStopFlag(&stop_);
}

ThreadedSource::~ThreadedSource() {
  stop();
}

core::SourceStatus ThreadedSource::status() const {
  core::SourceStatus s;
  {
    std::lock_guard lock(mutex_);
    s.state = state_;
    s.reason = reason_;
  }
  s.detail = backend_->detail();
  s.warning = backend_->warning();
  s.frame_rate_hz = backend_->frameRateHz();
  s.frames = frames_.load(std::memory_order_relaxed);
  s.retries = retries_.load(std::memory_order_relaxed);
  s.failures = failures_.load(std::memory_order_relaxed);
  s.last_frame_ns = last_frame_ns_.load(std::memory_order_relaxed);
  return s;
}

void ThreadedSource::start(core::FrameMailbox& out) {
  assert(!thread_.joinable() && "StereoSource::start() called twice without stop()");
  stop_.store(false);
  setState(core::SourceState::kConnecting, {});
  thread_ = std::thread([this, &out] { run(out); });
}

void ThreadedSource::stop() noexcept {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_all();
  thread_.join();
  setState(core::SourceState::kStopped, {});
}

void ThreadedSource::setState(core::SourceState s, std::string reason) {
  std::lock_guard lock(mutex_);
  state_ = s;
  reason_ = std::move(reason);
}

bool ThreadedSource::waitOrStop(int ms) {
  std::unique_lock lock(mutex_);
  return wake_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop_.load(); });
}

void ThreadedSource::waitInFinalState(core::SourceState s, std::string reason) {
  std::unique_lock lock(mutex_);
  state_ = s;
  reason_ = std::move(reason);
  wake_.wait(lock, [this] { return stop_.load(); });
}

void ThreadedSource::run(core::FrameMailbox& out) {
  core::StereoFrame frame;
  std::int64_t sequence = 0;
  int backoff_ms = retry_.initial_ms;
  bool first_open = true;
  while (!stop_.load()) {
    // A retry stays kNoSignal with its reason until a frame arrives: flashing "connecting"
    // between attempts would hide why the picture is gone (HUD, status, tests reading it).
    if (first_open) {
      setState(core::SourceState::kConnecting, {});
    } else {
      retries_.fetch_add(1, std::memory_order_relaxed);
    }
    first_open = false;
    if (auto st = backend_->open(); !st) {
      backend_->close();
      failures_.fetch_add(1, std::memory_order_relaxed);
      if (!backend_->retriesFailures()) {
        waitInFinalState(core::SourceState::kFailed, st.error().message);
        break;
      }
      setState(core::SourceState::kNoSignal, st.error().message);
      if (waitOrStop(backoff_ms)) break;
      backoff_ms = std::min(backoff_ms * 2, retry_.max_ms);
      continue;
    }
    bool running = false;
    ReadResult r;
    while (!stop_.load()) {
      r = backend_->read(frame);
      if (r.outcome != ReadOutcome::kFrame) break;
      if (backend_->waitsForConsumer()) {
        while (!stop_.load() && out.publishedCount() != out.takenCount())
          std::this_thread::sleep_for(std::chrono::microseconds(500));
        if (stop_.load()) break;
      }
      frame.sequence = sequence++;
      out.publish(frame);
      last_frame_ns_.store(frame.capture_ns, std::memory_order_relaxed);
      frames_.fetch_add(1, std::memory_order_relaxed);
      if (!running) {
        running = true;
        backoff_ms = retry_.initial_ms;  // a good frame resets the backoff
        setState(core::SourceState::kRunning, {});
      }
    }
    backend_->close();
    if (stop_.load()) break;
    if (r.outcome == ReadOutcome::kEnd) {
      waitInFinalState(core::SourceState::kEnded, r.reason);
      break;
    }
    failures_.fetch_add(1, std::memory_order_relaxed);
    if (!backend_->retriesFailures()) {
      waitInFinalState(core::SourceState::kFailed, r.reason);
      break;
    }
    setState(core::SourceState::kNoSignal, r.reason);
    if (waitOrStop(backoff_ms)) break;
    backoff_ms = std::min(backoff_ms * 2, retry_.max_ms);
  }
}

}  // namespace detail
}  // namespace periscope::capture
