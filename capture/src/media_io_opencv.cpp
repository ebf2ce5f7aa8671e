// capture/src/media_io_opencv.cpp — media_io.h inside the media back end: cv::imread/imwrite,
// cv::VideoCapture (FFmpeg) and cv::VideoWriter (Motion JPEG).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/src/media_backend.h"

namespace periscope::capture {
namespace {

class OpenCvVideoReader final : public VideoReader {
 public:
  explicit OpenCvVideoReader(cv::VideoCapture video) : video_(std::move(video)) {}
  int widthPx() const override { return static_cast<int>(video_.get(cv::CAP_PROP_FRAME_WIDTH)); }
  int heightPx() const override { return static_cast<int>(video_.get(cv::CAP_PROP_FRAME_HEIGHT)); }
  double frameCount() const override { return video_.get(cv::CAP_PROP_FRAME_COUNT); }
  bool read(cv::Mat& bgr) override { return video_.read(bgr) && !bgr.empty(); }

 private:
  cv::VideoCapture video_;
};

class OpenCvVideoWriter final : public VideoWriter {
 public:
  OpenCvVideoWriter(cv::VideoWriter video, std::filesystem::path file, cv::Size size)
      : video_(std::move(video)), file_(std::move(file)), size_(size) {}
  core::Status write(const cv::Mat& bgr) override {
    if (bgr.size() != size_ || bgr.type() != CV_8UC3)
      return core::Error{"video " + file_.string() + ": a frame of " + std::to_string(bgr.cols) +
                         "x" + std::to_string(bgr.rows) + " into a video of " +
                         std::to_string(size_.width) + "x" + std::to_string(size_.height)};
    video_.write(bgr);  // OpenCV reports nothing here; a failing disk shows at release
    return {};
  }

 private:
  cv::VideoWriter video_;
  std::filesystem::path file_;
  cv::Size size_;
};

}  // namespace

core::Result<cv::Mat> detail::readImageInBackend(const std::filesystem::path& file) {
  cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (m.empty()) return core::Error{file.string() + " is missing or not a readable image"};
  return m;
}

core::Status detail::writeImageInBackend(const std::filesystem::path& file, const cv::Mat& bgr) {
  try {
    if (cv::imwrite(file.string(), bgr)) return {};
  } catch (const cv::Exception& e) {  // an unknown extension throws
    return core::Error{"cannot write " + file.string() + ": " + e.what()};
  }
  return core::Error{"cannot write " + file.string()};
}

core::Result<std::unique_ptr<VideoReader>> detail::openVideoReaderInBackend(
    const std::filesystem::path& file) {
  cv::VideoCapture video;
  if (!video.open(file.string(), cv::CAP_FFMPEG) || !video.isOpened())
    return core::Error{file.string() + " is not a video FFmpeg can read"};
  return std::unique_ptr<VideoReader>(std::make_unique<OpenCvVideoReader>(std::move(video)));
}

core::Result<std::unique_ptr<VideoWriter>> detail::openVideoWriterInBackend(
    const std::filesystem::path& file, double fps_hz, int width_px, int height_px) {
  const cv::Size size(width_px, height_px);
  cv::VideoWriter video;
  if (!video.open(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_hz, size) ||
      !video.isOpened())
    return core::Error{"cannot write video " + file.string()};
  return std::unique_ptr<VideoWriter>(
      std::make_unique<OpenCvVideoWriter>(std::move(video), file, size));
}

}  // namespace periscope::capture
