// core/stereo_frame.h — one side-by-side stereo camera frame, as capture delivers and the
// renderer uploads it.
//
// The left eye is the left half of the image, the right eye the right half (Ovrvision layout,
// 1280x480 for 640x480 per eye). Pixels are row-major and tightly packed. A frame's buffer is
// reused from frame to frame (resize() keeps capacity), so steady-state capture allocates
// nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "core/clock.h"

namespace periscope::core {

enum class PixelFormat : std::uint8_t {
  kBgr8,  // OpenCV's native order
  kRgb8,
  kBgra8,
  kYuyv,  // 4:2:2, Y0 U Y1 V per two pixels (UVC cameras)
  kGray8,
};

constexpr int bytesPerPixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::kBgr8:
    case PixelFormat::kRgb8:
      return 3;
    case PixelFormat::kBgra8:
      return 4;
    case PixelFormat::kYuyv:
      return 2;
    case PixelFormat::kGray8:
      return 1;
  }
  return 0;
}

const char* pixelFormatName(PixelFormat f);

struct StereoFrame {
  int width_px = 0;  // whole side-by-side frame (both eyes)
  int height_px = 0;
  PixelFormat format = PixelFormat::kBgr8;
  std::vector<std::uint8_t> pixels;
  std::int64_t sequence = 0;   // per source, increasing; gaps are frames the source dropped
  TimestampNs capture_ns = 0;  // exposure time from the driver if known, else arrival time
  TimestampNs publish_ns = 0;  // when the frame entered the mailbox

  int eyeWidthPx() const { return width_px / 2; }
  std::size_t strideBytes() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(bytesPerPixel(format));
  }
  std::size_t sizeBytes() const { return strideBytes() * static_cast<std::size_t>(height_px); }
  // Sets the geometry and sizes the buffer, reusing its capacity (no allocation once warm).
  void resize(int width, int height, PixelFormat fmt) {
    width_px = width;
    height_px = height;
    format = fmt;
    pixels.resize(sizeBytes());
  }
  std::uint8_t* row(int y) { return pixels.data() + static_cast<std::size_t>(y) * strideBytes(); }
  const std::uint8_t* row(int y) const {
    return pixels.data() + static_cast<std::size_t>(y) * strideBytes();
  }
};

}  // namespace periscope::core
