// capture/src/media_backend.cpp — the program's side of the media back end: loads it on first use
// and forwards the file and uvc sources, the recorder and media_io.h to it.
#include "capture/src/media_backend.h"

#include <cstring>

#include "core/backend_library.h"

namespace periscope::capture {
namespace detail {

core::Result<const MediaBackendApi*> mediaBackend() {
  const core::BackendLibrary library{kMediaBackendFile, kMediaBackendEntry,
                                     "the media back end (video files, cameras, recording, "
                                     "image files: OpenCV videoio/imgcodecs and FFmpeg)"};
  auto entry = core::loadBackend(library);
  if (!entry) return entry.error();
  const auto* api = static_cast<const MediaBackendApi*>(*entry);
  if (api->abi != kMediaBackendAbi || api->table_size_bytes != sizeof(MediaBackendApi) ||
      !api->build_stamp || std::strcmp(api->build_stamp, mediaBackendBuildStamp()) != 0)
    return core::Error{std::string(kMediaBackendFile) + " is from another build (" +
                       (api->build_stamp ? api->build_stamp : "unknown") + ", this program is " +
                       mediaBackendBuildStamp() + "): install the matching package or rebuild"};
  return api;
}

}  // namespace detail

core::Result<std::unique_ptr<core::StereoSource>> makeFileSource(const FileSourceOptions& o) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"file source " + o.path.string() + ": " + api.error().message};
  return (*api)->make_file_source(o);
}

core::Result<std::unique_ptr<core::StereoSource>> makeUvcSource(const UvcSourceOptions& o) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"uvc source " + o.device + ": " + api.error().message};
  return (*api)->make_uvc_source(o);
}

core::Result<cv::Mat> readImage(const std::filesystem::path& file) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"reading " + file.string() + ": " + api.error().message};
  return (*api)->read_image(file);
}

core::Status writeImage(const std::filesystem::path& file, const cv::Mat& bgr) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"writing " + file.string() + ": " + api.error().message};
  return (*api)->write_image(file, bgr);
}

core::Result<std::unique_ptr<VideoReader>> openVideoReader(const std::filesystem::path& file) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"reading " + file.string() + ": " + api.error().message};
  return (*api)->open_video_reader(file);
}

core::Result<std::unique_ptr<VideoWriter>> openVideoWriter(const std::filesystem::path& file,
                                                           double fps_hz, int width_px,
                                                           int height_px) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"writing " + file.string() + ": " + api.error().message};
  return (*api)->open_video_writer(file, fps_hz, width_px, height_px);
}

// Recorder is a handle on the back end's writer.
struct Recorder::Impl {
  std::unique_ptr<detail::RecordingWriter> writer;
};

Recorder::Recorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Recorder::~Recorder() {
  (void)finish();
}

core::Result<std::unique_ptr<Recorder>> Recorder::open(const std::filesystem::path& path,
                                                       double fps_hz) {
  auto api = detail::mediaBackend();
  if (!api) return core::Error{"recording " + path.string() + ": " + api.error().message};
  auto writer = (*api)->open_recording(path, fps_hz);
  if (!writer) return writer.error();
  auto impl = std::make_unique<Impl>();
  impl->writer = std::move(*writer);
  return std::unique_ptr<Recorder>(new Recorder(std::move(impl)));  // private constructor
}

core::Status Recorder::setFrameRate(double fps_hz) {
  return impl_->writer->setFrameRate(fps_hz);
}
core::Status Recorder::write(const core::StereoFrame& frame) {
  return impl_->writer->write(frame);
}
core::Status Recorder::finish() {
  return impl_->writer->finish();
}
RecordFormat Recorder::format() const {
  return impl_->writer->format();
}
std::int64_t Recorder::framesWritten() const {
  return impl_->writer->framesWritten();
}
bool Recorder::failed() const {
  return impl_->writer->failed();
}
const std::filesystem::path& Recorder::path() const {
  return impl_->writer->path();
}

}  // namespace periscope::capture
