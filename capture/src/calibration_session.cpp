// capture/src/calibration_session.cpp — collect checked chessboard views from a source, then
// calibrate the pair.
#include "capture/calibration_session.h"

#include <chrono>
#include <cstdio>
#include <thread>

#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stop_signal.h"

namespace periscope::capture {

namespace {

void note(const SessionNotes& notes, NoteLevel level, const std::string& line) {
  if (notes) notes(level, line);
}

// The views accepted so far, pair by pair, with the number each was announced as.
struct Views {
  std::vector<BoardView> left, right;
  std::vector<int> numbers;  // the "view N" each accepted pair was announced as
  int tried = 0;
};

// Waits for the source's next frame. false: none will come (ended, failed: `failure` says why,
// or a stop request).
class FrameWait {
 public:
  FrameWait(core::StereoSource& source, core::FrameMailbox& mailbox, const SessionNotes& notes)
      : source_(source), mailbox_(mailbox), notes_(notes) {}

  bool next(core::StereoFrame& frame, std::string& failure) {
    while (!core::stopRequested()) {
      if (mailbox_.takeNewest(frame)) return true;
      const auto st = source_.status();
      if (st.state == core::SourceState::kEnded || st.state == core::SourceState::kFailed) {
        // The last frame is published before the state changes.
        if (mailbox_.takeNewest(frame)) return true;
        if (st.state == core::SourceState::kFailed) failure = st.reason;
        return false;
      }
      if (st.state == core::SourceState::kNoSignal) {
        const std::string line = core::sourceStateName(st.state) + std::string(": ") + st.reason;
        if (line != shown_state_)
          note(notes_, NoteLevel::kWarning, source_.name() + ": " + line + " (waiting)");
        shown_state_ = line;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

 private:
  core::StereoSource& source_;
  core::FrameMailbox& mailbox_;
  const SessionNotes& notes_;
  std::string shown_state_;  // live: the last no-signal state noted, so it is said once
};

// Checks one frame's two eyes; an accepted pair joins `views`. Each try is a progress note.
void tryView(const core::StereoFrame& frame, const CalibrationSessionOptions& o, Views& views,
             const SessionNotes& notes) {
  ++views.tried;
  auto l = detectBoardInEye(frame, 0, o.board, o.limits);
  auto r = detectBoardInEye(frame, 1, o.board, o.limits);
  char line[160];
  if (l && r) {
    views.left.push_back(*l);
    views.right.push_back(*r);
    views.numbers.push_back(views.tried);
    std::snprintf(line, sizeof line, "view %d accepted (%zu/%d), edge rise %.2f / %.2f px",
                  views.tried, views.left.size(), o.views, l->edge_rise_px, r->edge_rise_px);
    note(notes, NoteLevel::kProgress, line);
    return;
  }
  note(notes, NoteLevel::kProgress,
       "view " + std::to_string(views.tried) +
           " rejected: " + (!l ? "left: " + l.error().message : "right: " + r.error().message));
}

// The views of a whole session; `failure` is the source's reason when it failed.
Views collectViews(core::StereoSource& source, const CalibrationSessionOptions& o,
                   const SessionNotes& notes, core::StereoFrame& frame, std::string& failure) {
  core::FrameMailbox mailbox;
  source.start(mailbox);
  FrameWait wait(source, mailbox, notes);
  Views views;
  core::TimestampNs next_try = core::Clock::nowNs();
  while (static_cast<int>(views.left.size()) < o.views && wait.next(frame, failure)) {
    if (o.live && core::Clock::nowNs() < next_try) continue;
    next_try = core::Clock::nowNs() + o.every_ms * core::kNsPerMs;
    tryView(frame, o, views, notes);
  }
  source.stop();
  return views;
}

}  // namespace

CalibrationSession calibrateFromSource(core::StereoSource& source,
                                       const CalibrationSessionOptions& o,
                                       const SessionNotes& notes) {
  CalibrationSession session;
  core::StereoFrame frame;
  std::string failure;
  const Views views = collectViews(source, o, notes, frame, failure);
  session.tried = views.tried;
  if (!failure.empty()) {
    session.outcome = CalibrationOutcome::kSourceFailed;
    session.error = (o.live ? o.source_label : "input " + o.source_label) + ": " + failure;
    return session;
  }
  if (views.left.size() < 4) {
    session.outcome = CalibrationOutcome::kTooFewViews;
    session.error = "only " + std::to_string(views.left.size()) + " usable views of " +
                    std::to_string(views.tried) + " tried; need at least 4 (25 recommended)";
    return session;
  }
  auto result = calibrateStereo(views.left, views.right, o.board, frame.eyeWidthPx(),
                                frame.height_px, o.model);
  if (!result) {
    session.error = result.error().message;
    return session;
  }
  for (const auto& d : result->dropped)
    note(notes, NoteLevel::kWarning,
         "view " + std::to_string(views.numbers[d.index]) + " dropped: " + d.reason);
  session.outcome = CalibrationOutcome::kCalibrated;
  session.calibration = std::move(result->calibration);
  session.dropped = result->dropped.size();
  session.used = views.left.size() - session.dropped;
  session.calibration.origin =
      "periscope calibrate, " + std::to_string(session.used) + " views of " + o.source_label;
  return session;
}

std::string calibrationSummary(const CalibrationSession& s) {
  const core::StereoCalibration& c = s.calibration;
  char dropped[48] = "";
  if (s.dropped > 0) std::snprintf(dropped, sizeof dropped, ", %zu dropped", s.dropped);
  char line[320];
  std::snprintf(line, sizeof line,
                "stereo RMS %.3f px over %zu views (left eye %.3f px, right eye %.3f px)%s; left "
                "fx %.1f cx %.1f, right fx %.1f cx %.1f, baseline %.1f mm",
                c.rms_px, s.used, c.left_rms_px, c.right_rms_px, dropped, c.left.intrinsics.fx_px,
                c.left.intrinsics.cx_px, c.right.intrinsics.fx_px, c.right.intrinsics.cx_px,
                c.right_from_left_mm.norm());
  return line;
}

}  // namespace periscope::capture
