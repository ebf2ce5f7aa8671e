// capture/src/record_session.cpp — a source's frames into a recorder, with limits, status notes
// and the reasons a recording stopped.
#include "capture/record_session.h"

#include <chrono>
#include <cstdio>
#include <thread>

#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stop_signal.h"

namespace periscope::capture {

namespace {

// One recording in progress: the loop's state, each step a short method.
class Session {
 public:
  Session(core::StereoSource& source, Recorder& recorder, const RecordLimits& limits,
          const SessionNotes& notes)
      : source_(source), recorder_(recorder), limits_(limits), notes_(notes) {}

  RecordSession run() {
    source_.start(mailbox_);
    start_ns_ = last_print_ns_ = signal_seen_ns_ = core::Clock::nowNs();
    while (!core::stopRequested() && step()) {
    }
    result_.last = source_.status();  // read before stop() resets it
    source_.stop();
    if (auto st = recorder_.finish(); !st) fail(RecordOutcome::kWriteFailed, st.error().message);
    result_.written = recorder_.framesWritten();
    result_.dropped = mailbox_.droppedCount();
    result_.cut_short = recorder_.failed();
    if (result_.written == 0 && result_.outcome == RecordOutcome::kRecorded)
      result_.outcome = RecordOutcome::kNoFrames;
    return result_;
  }

 private:
  // One turn of the loop; false when the recording is over.
  bool step() {
    const core::TimestampNs now = core::Clock::nowNs();
    if (limits_.duration_s > 0 && core::nsToS(now - start_ns_) >= limits_.duration_s) return false;
    if (limits_.max_frames > 0 && recorder_.framesWritten() >= limits_.max_frames) return false;
    if (now - last_print_ns_ >= 500 * core::kNsPerMs) noteStatus(now);
    if (mailbox_.takeNewest(frame_)) {
      signal_seen_ns_ = now;
      return writeFrame();
    }
    const core::SourceStatus status = source_.status();
    if (!status.warning.empty() && status.warning != warned_) {
      note(NoteLevel::kWarning, source_.name() + ": " + status.warning);
      warned_ = status.warning;
    }
    if (status.state == core::SourceState::kEnded || status.state == core::SourceState::kFailed) {
      // The source publishes its last frame before it changes state: take it first.
      if (mailbox_.takeNewest(frame_) && !writeFrame()) return false;
      if (status.state == core::SourceState::kFailed)
        fail(RecordOutcome::kSourceFailed,
             "source " + source_.name() + " failed: " + status.reason);
      return false;
    }
    if (!watchSignal(status, now)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return true;
  }

  // false: no signal for longer than the limit.
  bool watchSignal(const core::SourceStatus& status, core::TimestampNs now) {
    if (status.state == core::SourceState::kRunning) {
      signal_seen_ns_ = now;
      return true;
    }
    if (limits_.no_signal_timeout_s <= 0 ||
        core::nsToS(now - signal_seen_ns_) < limits_.no_signal_timeout_s)
      return true;
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.1f", limits_.no_signal_timeout_s);
    fail(RecordOutcome::kSourceFailed,
         "no signal from " + source_.name() + " for " + seconds + " s: " +
             (status.reason.empty() ? core::sourceStateName(status.state) : status.reason));
    return false;
  }

  bool writeFrame() {
    if (recorder_.framesWritten() == 0) {
      // The container declares the source's own rate (a recording's, not camera.fps_hz).
      const double rate_hz = source_.status().frame_rate_hz;
      if (rate_hz >= 1 && rate_hz <= 1000) (void)recorder_.setFrameRate(rate_hz);
    }
    if (auto st = recorder_.write(frame_); !st) {
      fail(RecordOutcome::kWriteFailed, st.error().message);
      return false;
    }
    return true;
  }

  void noteStatus(core::TimestampNs now) {
    const auto shown = source_.status();
    const std::int64_t frames = recorder_.framesWritten();
    const double dt = core::nsToS(now - last_print_ns_);
    char line[160];
    std::snprintf(line, sizeof line, "record: %lld frames, %.1f fps, %llu dropped, source %s",
                  static_cast<long long>(frames), (frames - last_frames_) / dt,
                  static_cast<unsigned long long>(mailbox_.droppedCount()),
                  core::sourceStateName(shown.state));
    note(NoteLevel::kStatus, line + (shown.reason.empty() ? "" : ": " + shown.reason));
    last_print_ns_ = now;
    last_frames_ = frames;
  }

  void fail(RecordOutcome outcome, std::string why) {
    result_.errors.push_back(std::move(why));
    // A write or close failure decides the outcome over a source failure.
    if (result_.outcome != RecordOutcome::kWriteFailed) result_.outcome = outcome;
  }

  void note(NoteLevel level, const std::string& line) {
    if (notes_) notes_(level, line);
  }

  core::StereoSource& source_;
  Recorder& recorder_;
  const RecordLimits& limits_;
  const SessionNotes& notes_;
  core::FrameMailbox mailbox_;
  core::StereoFrame frame_;
  core::TimestampNs start_ns_ = 0, last_print_ns_ = 0;
  core::TimestampNs signal_seen_ns_ = 0;  // last moment the source was running (or started)
  std::int64_t last_frames_ = 0;
  std::string warned_;
  RecordSession result_;
};

}  // namespace

RecordSession recordFromSource(core::StereoSource& source, Recorder& recorder,
                               const RecordLimits& limits, const SessionNotes& notes) {
  return Session(source, recorder, limits, notes).run();
}

}  // namespace periscope::capture
