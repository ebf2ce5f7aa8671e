// core/stereo_source.h — newest-frame stereo capture: the interface every camera implements
// (capture's uvc, pair, file and synthetic sources, network's stream from the robot node, the
// simulated cell's camera). It lives in core so that a part can provide a camera without linking
// the parts that show, stream or record it; app/'s camera registry opens them all.
//
// A source runs its own capture thread between start() and stop() and publishes each frame into
// a FrameMailbox; it never blocks on the consumer. A device or file that fails or disappears
// puts the source into kNoSignal with a reason, and it retries with backoff (doubling from
// retry_initial_ms to retry_max_ms); it never takes the process down. A source that cannot
// succeed by retrying (a one-shot replay whose file is missing or stops decoding) goes to
// kFailed instead and stays there: a tool reading it ends with the reason, a display keeps
// refreshing and shows it.
//
// A consumer tells the three ways frames stop apart by the state: kEnded (all there was),
// kFailed (gave up; `reason`), kConnecting / kNoSignal (no signal yet; it may still come).
//
// Threads: start(), stop() and the destructor from one owning thread; status() from any thread.
// Ownership: the caller owns the source (std::unique_ptr) and the mailbox; the mailbox must
// outlive stop(). The destructor stops the source.
#pragma once

#include <cstdint>
#include <string>

#include "core/clock.h"
#include "core/frame_mailbox.h"

namespace periscope::core {

enum class SourceState : std::uint8_t {
  kStopped,     // not started, or stopped
  kConnecting,  // opening the device or file
  kRunning,     // frames flowing
  kNoSignal,    // failed or gone; `reason` says why; retrying with backoff
  kEnded,       // a file source reached its end and does not loop
  kFailed,      // gave up for good; `reason` names the file or device and why; no retry
};
const char* sourceStateName(SourceState s);

struct SourceStatus {
  SourceState state = SourceState::kStopped;
  std::string reason;             // why kNoSignal / kEnded / kFailed; empty otherwise
  std::string detail;             // backend facts: controls accepted, pairing skew, file length
  std::string warning;            // a problem the source works around (timestamps CSV too short)
  double frame_rate_hz = 0;       // the source's own rate (a recording's, the device's); 0 unknown
  std::int64_t frames = 0;        // published since start()
  std::int64_t retries = 0;       // reopen attempts after a failure
  std::int64_t failures = 0;      // open or read failures
  TimestampNs last_frame_ns = 0;  // capture_ns of the last published frame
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

}  // namespace periscope::core
