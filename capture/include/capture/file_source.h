// capture/file_source.h — replays a recording as a stereo source.
//
// Implemented features:
//  [x] any video container and codec OpenCV's FFmpeg reads (FFV1/Matroska from `periscope
//      record`, MJPEG, H.264, ...), an image folder (sorted by name) or a printf pattern
//      (frame_%06d.png)
//  [x] timestamps sidecar CSV with a `capture_ns` column (what `periscope record` writes):
//      realtime pacing follows the recorded intervals; without one, the video's own rate or
//      fps_hz
//  [x] pacing realtime, fast, or consumer (every frame, as fast as the consumer takes them);
//      loop, or stop at the end in state kEnded
//  [x] a missing path, an unreadable file or a decode error (a truncated file: fewer frames
//      than its header promised) is kNoSignal with the reason, retried with backoff
// capture_ns is the moment the frame is released (the replay's own clock), so latency
// measured downstream is real; the recorded time only sets the pacing.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "capture/stereo_source.h"
#include "core/result.h"

namespace periscope::capture {

struct FileSourceOptions {
  std::filesystem::path path;
  std::filesystem::path timestamps_csv;  // empty: defaultTimestampsPath(path) when it exists
  bool realtime = true;                  // false: as fast as frames decode
  bool wait_for_consumer = false;        // publish only after the previous frame was taken:
                                         // every frame reaches a tool (record, calibrate)
  bool loop = true;
  double fps_hz = 60;  // pacing when neither timestamps nor the video give one
  int retry_initial_ms = 250;
  int retry_max_ms = 4000;
};

// `<folder>/timestamps.csv` for an image folder, `<file>.timestamps.csv` otherwise.
std::filesystem::path defaultTimestampsPath(const std::filesystem::path& recording);

// Errors: an empty path. A path that does not exist is not an error here: the source reports
// no signal and retries (the file may appear).
core::Result<std::unique_ptr<StereoSource>> makeFileSource(const FileSourceOptions& options);

}  // namespace periscope::capture
