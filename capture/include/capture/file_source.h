// capture/file_source.h — replays a recording as a stereo source.
//
// Implemented features:
//  [x] any video container and codec OpenCV's FFmpeg backend reads (FFV1/Matroska from
//      `periscope record`, MJPEG, H.264, ...), an image folder (sorted by name) or a printf
//      pattern (frame_%06d.png, counting from 0 or 1)
//  [x] the frame size is checked against media_limits.h from the header, before decoding
//  [x] timestamps sidecar CSV with a `capture_ns` column (what `periscope record` writes):
//      realtime pacing follows the recorded intervals; without one, the video's own rate or
//      fps_hz. A CSV shorter than the video (a recording cut off by a kill) is used as far as
//      it goes, later frames follow the video's timing, and status().warning says so; a last
//      row without its newline (torn by the kill) is ignored
//  [x] pacing realtime, fast, or consumer (every frame, as fast as the consumer takes them);
//      loop, or stop at the end in state kEnded
//  [x] capture_ns: realtime and fast pacing stamp the moment the frame is released (the
//      replay's own clock, so latency measured downstream is real); consumer pacing stamps the
//      recorded capture time (the CSV, else the container's timestamps from the first frame's
//      release), so a copy made by `periscope record` keeps the original timing
//  [x] loop = false (a one-shot replay): a missing path, a file that is not a video, a frame
//      that does not decode or a file that ends before the frame count its header promised is
//      final: state kFailed, reason "... ended early at frame N of M ..." and the like; it is
//      never reopened (that would replay frames already delivered)
//  [x] loop = true (a feed for the headset): the same failures are kNoSignal with the reason,
//      retried with backoff (a file that appears or is replaced later plays)
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct FileSourceOptions {
  std::filesystem::path path;
  std::filesystem::path timestamps_csv;  // empty: defaultTimestampsPath(path) when it exists
  bool realtime = true;                  // false: as fast as frames decode
  bool wait_for_consumer = false;        // publish only after the previous frame was taken:
                                         // every frame reaches a tool (record, calibrate),
                                         // stamped with its recorded capture time
  bool loop = true;
  double fps_hz = 60;  // pacing when neither timestamps nor the video give one
  int retry_initial_ms = 250;
  int retry_max_ms = 4000;
};

// `<folder>/timestamps.csv` for an image folder, `<file>.timestamps.csv` otherwise.
std::filesystem::path defaultTimestampsPath(const std::filesystem::path& recording);

// Errors: an empty path or a non-positive rate. A path that does not exist is not an error
// here: the source reports it (kFailed without loop, kNoSignal and retries with loop).
core::Result<std::unique_ptr<core::StereoSource>> makeFileSource(const FileSourceOptions& options);

}  // namespace periscope::capture
