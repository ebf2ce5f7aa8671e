// capture/recorder.h — writes frames to a lossless recording plus a timestamps CSV, in a form
// the file source plays back (file_source.h).
//
// Formats: FFV1 in Matroska (`.mkv`, through FFmpeg's libavformat/libavcodec: every frame a
// keyframe in its own cluster) or a PNG sequence (a folder of frame_000000.png ...). The sidecar
// CSV (defaultTimestampsPath) has one row per frame: frame_index, seq_index, capture_ns,
// publish_ns. finish() (or the destructor) closes the container with its index and duration.
//
// Nothing is lost silently. Each write() hands the frame and then its CSV row to the kernel
// before it returns, so a process killed at any moment leaves a file that plays up to the last
// frame written (at most the frame in flight is lost) with a CSV that covers it. A write that
// fails (ENOSPC, EIO, EFBIG) is reported by that write(): the files are cut back to the frames
// before it, framesWritten() is exactly what plays, and the recording takes no more frames.
// "Written" means handed to the kernel: it survives the process, not a power cut (no fsync).
//
// Threads: one thread at a time. Not for the render thread: write() encodes and does disk I/O.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>

#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::capture {

enum class RecordFormat { kFfv1Matroska, kPngSequence };

class Recorder {
 public:
  // `.mkv` -> FFV1/Matroska, a path without extension or ending in '/' -> PNG folder. Errors:
  // an unknown extension, a folder or file that cannot be created.
  static core::Result<std::unique_ptr<Recorder>> open(const std::filesystem::path& path,
                                                      double fps_hz);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // The rate the container declares (1..1000 Hz); until the first write(), which creates the
  // container. Errors: out of range or too late.
  core::Status setFrameRate(double fps_hz);

  // The first frame fixes the size; a later frame of another size is an error. After a failed
  // write every write fails.
  core::Status write(const core::StereoFrame& frame);
  // Idempotent; reports a failure to close the files. With no frame written it removes what
  // open() created (the CSV, the PNG folder), so a recording that got nothing leaves nothing.
  core::Status finish();

  RecordFormat format() const;
  std::int64_t framesWritten() const;  // frames in the files, each with its CSV row
  bool failed() const;                 // a write failed: the recording is cut at framesWritten()
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  explicit Recorder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::capture
