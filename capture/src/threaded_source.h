// capture/src/threaded_source.h — the capture thread, state machine and retry/backoff that every
// backend shares; a backend only opens, reads and closes its device (internal header).
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/stereo_source.h"

namespace periscope::capture::detail {

// kError: this read failed; the runner reopens with backoff unless the backend does not retry
// failures (then the source goes to kFailed, like an open() that fails).
enum class ReadOutcome : std::uint8_t { kFrame, kEnd, kError };

struct ReadResult {
  ReadOutcome outcome = ReadOutcome::kFrame;
  std::string reason;  // kEnd / kError only (the frame path stays allocation-free)
};

// Called only on the capture thread, in the order open, read..., close (close after a failed
// open too). read() paces itself: it returns when the next frame is due or has arrived. It must
// return within about 100 ms so stop() stays prompt.
class Backend {
 public:
  virtual ~Backend() = default;
  virtual core::Status open() = 0;
  // Fills pixels, geometry and capture_ns; the runner sets sequence and publishes.
  virtual ReadResult read(core::StereoFrame& frame) = 0;
  virtual void close() noexcept = 0;
  virtual std::string detail() const { return {}; }   // any thread; for core::SourceStatus::detail
  virtual std::string warning() const { return {}; }  // any thread; for core::SourceStatus::warning
  virtual double frameRateHz() const { return 0; }    // any thread; 0 while unknown
  // False: a failed open() or read is final (state kFailed, no reopen). A one-shot replay
  // answers false: reopening it would replay frames already delivered.
  virtual bool retriesFailures() const { return true; }
  // True: publish only once the consumer took the previous frame (replaying a recording for a
  // tool that needs every frame). Live sources never wait.
  virtual bool waitsForConsumer() const { return false; }

  // Set by ThreadedSource before open(); backends that wait long poll it through this.
  void bindStopFlag(const std::atomic<bool>* stop) { stop_ = stop; }

 protected:
  // Sleeps until `deadline_ns` in short steps; false if a stop was asked meanwhile.
  bool sleepUntilOrStop(core::TimestampNs deadline_ns) const;
  bool stopAsked() const { return stop_ && stop_->load(std::memory_order_relaxed); }

 private:
  const std::atomic<bool>* stop_ = nullptr;
};

struct RetryPolicy {
  int initial_ms = 250;
  int max_ms = 4000;
};

class ThreadedSource final : public core::StereoSource {
 public:
  ThreadedSource(std::string name, std::unique_ptr<Backend> backend, RetryPolicy retry);
  ~ThreadedSource() override;
  const std::string& name() const override { return name_; }
  core::SourceStatus status() const override;
  void start(core::FrameMailbox& out) override;
  void stop() noexcept override;

 private:
  void run(core::FrameMailbox& out);
  void setState(core::SourceState s, std::string reason);
  bool waitOrStop(int ms);  // true if stop was asked during the wait
  // Enters kEnded or kFailed and parks the thread until stop().
  void waitInFinalState(core::SourceState s, std::string reason);

  std::string name_;
  std::unique_ptr<Backend> backend_;
  RetryPolicy retry_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;  // guards state_ and reason_ (changed on transitions only)
  std::condition_variable wake_;
  core::SourceState state_ = core::SourceState::kStopped;
  std::string reason_;
  std::atomic<std::int64_t> frames_{0};
  std::atomic<std::int64_t> retries_{0};
  std::atomic<std::int64_t> failures_{0};
  std::atomic<core::TimestampNs> last_frame_ns_{0};
};

}  // namespace periscope::capture::detail
