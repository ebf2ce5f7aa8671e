// capture/media_io.h — still images and whole videos through OpenCV's codecs, for tools that
// read or write media files outside a live source (`periscope render`).
//
// The codecs live in the media back end, loaded on first use (core/backend_library.h): the first
// call of any function here may fail with an error saying the back end is missing.
// Threads: a reader or writer from one thread at a time; the functions from any thread.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

#include "core/result.h"

namespace periscope::capture {

// An 8-bit BGR image. Errors: missing, unreadable or not an image (named by its path).
core::Result<cv::Mat> readImage(const std::filesystem::path& file);
// PNG, JPEG, ... by the file's extension. Errors name the file.
core::Status writeImage(const std::filesystem::path& file, const cv::Mat& bgr);

class VideoReader {
 public:
  virtual ~VideoReader() = default;
  virtual int widthPx() const = 0;
  virtual int heightPx() const = 0;
  virtual double frameCount() const = 0;  // the container's estimate; <= 0 unknown
  // The next frame as 8-bit BGR; false at the end or on a frame that does not decode.
  virtual bool read(cv::Mat& bgr) = 0;
};
// Through FFmpeg only (other OpenCV back ends would guess at a file that is not a video, and print
// noise). Error: the file is not a video FFmpeg can read.
core::Result<std::unique_ptr<VideoReader>> openVideoReader(const std::filesystem::path& file);

class VideoWriter {
 public:
  virtual ~VideoWriter() = default;
  // Frames must have the size the writer was opened with.
  virtual core::Status write(const cv::Mat& bgr) = 0;
};
// Motion JPEG at `fps_hz` in the container the extension names (.avi, .mp4, .mkv, .mov).
core::Result<std::unique_ptr<VideoWriter>> openVideoWriter(const std::filesystem::path& file,
                                                           double fps_hz, int width_px,
                                                           int height_px);

}  // namespace periscope::capture
