// capture/stereo_source.h — newest-frame stereo capture: the interface every backend implements.
//
// A source runs its own capture thread between start() and stop() and publishes each frame into
// a FrameMailbox; it never blocks on the consumer. A device or file that fails or disappears
// puts the source into kNoSignal with a reason, and it retries with backoff (doubling from
// retry_initial_ms to retry_max_ms); it never takes the process down.
//
// Threads: start(), stop() and the destructor from one owning thread; status() from any thread.
// Ownership: the caller owns the source (std::unique_ptr) and the mailbox; the mailbox must
// outlive stop(). The destructor stops the source.
#pragma once

#include <cstdint>
#include <string>

#include "capture/frame_mailbox.h"
#include "core/clock.h"

namespace periscope::capture {

enum class SourceState : std::uint8_t {
  kStopped,     // not started, or stopped
  kConnecting,  // opening the device or file
  kRunning,     // frames flowing
  kNoSignal,    // failed or gone; `reason` says why; retrying with backoff
  kEnded,       // a file source reached its end and does not loop
};
const char* sourceStateName(SourceState s);

struct SourceStatus {
  SourceState state = SourceState::kStopped;
  std::string reason;         // why kNoSignal / kEnded; empty otherwise
  std::string detail;         // backend facts: controls accepted, pairing skew, file length
  std::int64_t frames = 0;    // published since start()
  std::int64_t retries = 0;   // reopen attempts after a failure
  std::int64_t failures = 0;  // open or read failures
  core::TimestampNs last_frame_ns = 0;  // capture_ns of the last published frame
};

class StereoSource {
 public:
  virtual ~StereoSource() = default;
  virtual const std::string& name() const = 0;  // "synthetic", "file /x/y.mkv", "uvc /dev/video0"
  virtual SourceStatus status() const = 0;
  // Starts the capture thread publishing into `out`. Calling start() twice is a programmer error.
  virtual void start(FrameMailbox& out) = 0;
  // Stops and joins the capture thread, closes the device. Idempotent.
  virtual void stop() noexcept = 0;
};

}  // namespace periscope::capture
