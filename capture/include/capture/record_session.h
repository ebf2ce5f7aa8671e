// capture/record_session.h — `periscope record`'s loop: a running source's frames into a
// Recorder until a limit, a stop request, the source's end, or a failure, with what was kept.
//
// Threads: runs on the caller's thread; the source's capture thread publishes into a mailbox the
// session owns. Ownership: the caller owns the source and the recorder; the session starts and
// stops the source and finishes the recorder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/recorder.h"
#include "capture/session_notes.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct RecordLimits {
  std::int64_t max_frames = 0;      // 0: no limit
  double duration_s = 0;            // 0: no limit
  double no_signal_timeout_s = 10;  // give up after this long without signal; 0: wait for ever
};

enum class RecordOutcome {
  kRecorded,
  kWriteFailed,   // the output could not be written or closed
  kNoFrames,      // stopped (stop request, limit) before any frame arrived
  kSourceFailed,  // the source failed, or stayed without signal too long
};

struct RecordSession {
  RecordOutcome outcome = RecordOutcome::kRecorded;
  std::vector<std::string> errors;  // in the order they happened: write, close, source
  std::int64_t written = 0;         // frames in the files (Recorder::framesWritten)
  std::uint64_t dropped = 0;        // frames the mailbox replaced before they were taken
  bool cut_short = false;           // a write failed: the recording ends at `written`
  core::SourceStatus last;          // what the source last said, before it was stopped
};

// Starts `source` and records until a limit, the source's end or failure, or
// core::stopRequested(). Every 500 ms a kStatus note (frames, rate, drops, source state); each
// new source warning a kWarning note. The container declares the source's own rate where it
// gives one (a recording's, not the configured rate).
RecordSession recordFromSource(core::StereoSource& source, Recorder& recorder,
                               const RecordLimits& limits, const SessionNotes& notes);

}  // namespace periscope::capture
