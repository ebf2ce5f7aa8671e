// capture/calibration_session.h — `periscope calibrate`'s loop: chessboard views from a running
// camera or a recording, each checked and announced, until enough are accepted or the source
// ends; then the stereo calibration of the accepted pairs (board_calibration.h).
//
// Threads: runs on the caller's thread; the source's capture thread publishes into a mailbox the
// session owns. Ownership: the caller owns the source; the session starts and stops it.
#pragma once

#include <string>
#include <vector>

#include "capture/board_calibration.h"
#include "capture/session_notes.h"
#include "core/camera_model.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct CalibrationSessionOptions {
  BoardSpec board;
  ViewCheckLimits limits;
  core::DistortionModel model = core::DistortionModel::kFisheye;
  int views = 25;  // accepted views to collect, 4..500
  // true: a live camera, views tried every `every_ms` so the board can move; false: a recording
  // played once, every frame tried.
  bool live = true;
  int every_ms = 700;
  std::string source_label;  // names the source in errors and in the calibration's origin
};

enum class CalibrationOutcome {
  kCalibrated,
  kSourceFailed,       // the source failed; `error` has its reason
  kTooFewViews,        // under 4 usable views before the source ended (or a stop request)
  kCalibrationFailed,  // OpenCV could not calibrate the views it had
};

struct CalibrationSession {
  CalibrationOutcome outcome = CalibrationOutcome::kCalibrationFailed;
  std::string error;                    // why, unless kCalibrated
  core::StereoCalibration calibration;  // kCalibrated: `origin` names the views and the source
  int tried = 0;                        // views tried
  std::size_t used = 0;                 // views the calibration used
  std::size_t dropped = 0;              // accepted views calibration then dropped (each noted)
};

// Starts `source`, collects views (each accepted or rejected view is a kProgress note, a source
// without signal a kWarning once per reason), stops it and calibrates. Ends early, with the
// views it has, on core::stopRequested().
CalibrationSession calibrateFromSource(core::StereoSource& source,
                                       const CalibrationSessionOptions& options,
                                       const SessionNotes& notes);

// One line on a calibrated session: stereo and per-eye RMS, views used (and dropped), each
// eye's fx and cx, the baseline in mm.
std::string calibrationSummary(const CalibrationSession& session);

}  // namespace periscope::capture
