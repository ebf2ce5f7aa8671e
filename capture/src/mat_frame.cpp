// capture/src/mat_frame.cpp — cv::Mat <-> StereoFrame copies and conversions.
#include "capture/src/mat_frame.h"

#include <cstring>
#include <opencv2/imgproc.hpp>

namespace periscope::capture::detail {

namespace {
int matType(core::PixelFormat f) {
  switch (f) {
    case core::PixelFormat::kBgr8:
    case core::PixelFormat::kRgb8:
      return CV_8UC3;
    case core::PixelFormat::kBgra8:
      return CV_8UC4;
    case core::PixelFormat::kYuyv:
      return CV_8UC2;
    case core::PixelFormat::kGray8:
      return CV_8UC1;
  }
  return CV_8UC1;
}
}  // namespace

bool copyMatToFrame(const cv::Mat& image, core::StereoFrame& frame) {
  core::PixelFormat format;
  switch (image.type()) {
    case CV_8UC1:
      format = core::PixelFormat::kGray8;
      break;
    case CV_8UC3:
      format = core::PixelFormat::kBgr8;
      break;
    case CV_8UC4:
      format = core::PixelFormat::kBgra8;
      break;
    default:
      return false;
  }
  frame.resize(image.cols, image.rows, format);
  const std::size_t row_bytes = frame.strideBytes();
  for (int y = 0; y < image.rows; ++y) std::memcpy(frame.row(y), image.ptr(y), row_bytes);
  return true;
}

cv::Mat frameAsMat(core::StereoFrame& frame) {
  return cv::Mat(frame.height_px, frame.width_px, matType(frame.format), frame.pixels.data(),
                 frame.strideBytes());
}

cv::Mat frameAsMat(const core::StereoFrame& frame) {
  return frameAsMat(const_cast<core::StereoFrame&>(frame));  // read-only use by contract
}

void frameToBgr(const core::StereoFrame& frame, cv::Mat& out) {
  const cv::Mat in = frameAsMat(frame);
  switch (frame.format) {
    case core::PixelFormat::kBgr8:
      in.copyTo(out);
      break;
    case core::PixelFormat::kRgb8:
      cv::cvtColor(in, out, cv::COLOR_RGB2BGR);
      break;
    case core::PixelFormat::kBgra8:
      cv::cvtColor(in, out, cv::COLOR_BGRA2BGR);
      break;
    case core::PixelFormat::kYuyv:
      cv::cvtColor(in, out, cv::COLOR_YUV2BGR_YUYV);
      break;
    case core::PixelFormat::kGray8:
      cv::cvtColor(in, out, cv::COLOR_GRAY2BGR);
      break;
  }
}

}  // namespace periscope::capture::detail
