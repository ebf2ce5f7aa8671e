// capture/recorder.h — writes frames to a lossless recording plus a timestamps CSV, in a form
// the file source plays back (file_source.h).
//
// Formats: FFV1 in Matroska (`.mkv`, through OpenCV's FFmpeg backend; Debian's OpenCV 4.6 has
// it) or a PNG sequence (a folder of frame_000000.png ...). The sidecar CSV
// (defaultTimestampsPath) has one row per frame: frame_index, seq_index, capture_ns,
// publish_ns. finish() (or the destructor) closes the container so the file plays.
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

  // The first frame fixes the size; a later frame of another size is an error.
  core::Status write(const core::StereoFrame& frame);
  core::Status finish();  // idempotent

  RecordFormat format() const;
  std::int64_t framesWritten() const;
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  explicit Recorder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::capture
