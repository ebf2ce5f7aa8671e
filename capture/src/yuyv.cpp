// capture/src/yuyv.cpp — YUYV -> RGB through OpenCV on Mat headers over the caller's buffers.
#include "capture/src/yuyv.h"

#include <cassert>
#include <opencv2/imgproc.hpp>

namespace periscope::capture {

void convertYuyvToRgb(const std::uint8_t* yuyv, std::size_t yuyv_stride, std::uint8_t* rgb,
                      std::size_t rgb_stride, int width_px, int height_px) {
  assert(width_px % 2 == 0 && "YUYV holds pixel pairs: the width must be even");
  const cv::Mat in(height_px, width_px, CV_8UC2, const_cast<std::uint8_t*>(yuyv), yuyv_stride);
  cv::Mat out(height_px, width_px, CV_8UC3, rgb, rgb_stride);
  cv::cvtColor(in, out, cv::COLOR_YUV2RGB_YUYV);  // right size and type: writes in place
  assert(out.data == rgb && "cvtColor reallocated the output");
}

void convertYuyvToRgb(const core::StereoFrame& in, core::StereoFrame& out) {
  out.resize(in.width_px, in.height_px, core::PixelFormat::kRgb8);
  out.sequence = in.sequence;
  out.capture_ns = in.capture_ns;
  out.publish_ns = in.publish_ns;
  convertYuyvToRgb(in.pixels.data(), in.strideBytes(), out.pixels.data(), out.strideBytes(),
                   in.width_px, in.height_px);
}

}  // namespace periscope::capture
