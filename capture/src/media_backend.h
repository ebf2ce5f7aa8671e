// capture/src/media_backend.h — the table of entry points the media back end (libperiscope_media,
// loaded on first use) gives the rest of capture (internal header).
//
// The back end holds everything that needs OpenCV's videoio and imgcodecs or FFmpeg: the file and
// uvc sources, the recorder, media_io.h. It is built with the same compiler and headers as the
// program that loads it, so the table passes C++ types; kMediaBackendAbi and the build stamp
// turn a back end from another build into a clear error instead of a crash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

#include "capture/file_source.h"
#include "capture/media_io.h"
#include "capture/recorder.h"
#include "capture/uvc/uvc_source.h"
#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture::detail {

// What Recorder (recorder.h) forwards to; the same contract.
class RecordingWriter {
 public:
  virtual ~RecordingWriter() = default;
  virtual core::Status setFrameRate(double fps_hz) = 0;
  virtual core::Status write(const core::StereoFrame& frame) = 0;
  virtual core::Status finish() = 0;
  virtual RecordFormat format() const = 0;
  virtual std::int64_t framesWritten() const = 0;
  virtual bool failed() const = 0;
  virtual const std::filesystem::path& path() const = 0;
};

// Bump when a signature in MediaBackendApi changes.
inline constexpr std::uint32_t kMediaBackendAbi = 1;

struct MediaBackendApi {
  std::uint32_t abi = kMediaBackendAbi;
  std::uint32_t table_size_bytes = sizeof(MediaBackendApi);
  const char* build_stamp = nullptr;  // mediaBackendBuildStamp() of the back end's build

  core::Result<std::unique_ptr<core::StereoSource>> (*make_file_source)(const FileSourceOptions&);
  core::Result<std::unique_ptr<core::StereoSource>> (*make_uvc_source)(const UvcSourceOptions&);
  core::Result<std::unique_ptr<RecordingWriter>> (*open_recording)(const std::filesystem::path&,
                                                                   double fps_hz);
  core::Result<cv::Mat> (*read_image)(const std::filesystem::path&);
  core::Status (*write_image)(const std::filesystem::path&, const cv::Mat&);
  core::Result<std::unique_ptr<VideoReader>> (*open_video_reader)(const std::filesystem::path&);
  core::Result<std::unique_ptr<VideoWriter>> (*open_video_writer)(const std::filesystem::path&,
                                                                  double fps_hz, int width_px,
                                                                  int height_px);
};

// Project version and compiler: equal in a program and a back end from the same build.
inline const char* mediaBackendBuildStamp() {
  return PERISCOPE_CAPTURE_BUILD_STAMP " " __VERSION__;
}

inline constexpr const char* kMediaBackendFile = "libperiscope_media.so";
inline constexpr const char* kMediaBackendEntry = "periscope_media_backend_v1";

// The loaded back end's table (loading it the first time). Error: missing, unloadable, or from
// another build.
core::Result<const MediaBackendApi*> mediaBackend();

// The back end's implementations (capture/file, capture/uvc, recorder.cpp, media_io_opencv.cpp),
// linked only into libperiscope_media.
core::Result<std::unique_ptr<core::StereoSource>> makeFileSourceInBackend(
    const FileSourceOptions& o);
core::Result<std::unique_ptr<core::StereoSource>> makeUvcSourceInBackend(const UvcSourceOptions& o);
core::Result<std::unique_ptr<RecordingWriter>> openRecordingInBackend(
    const std::filesystem::path& path, double fps_hz);
core::Result<cv::Mat> readImageInBackend(const std::filesystem::path& file);
core::Status writeImageInBackend(const std::filesystem::path& file, const cv::Mat& bgr);
core::Result<std::unique_ptr<VideoReader>> openVideoReaderInBackend(
    const std::filesystem::path& file);
core::Result<std::unique_ptr<VideoWriter>> openVideoWriterInBackend(
    const std::filesystem::path& file, double fps_hz, int width_px, int height_px);

}  // namespace periscope::capture::detail
