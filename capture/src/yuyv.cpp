// capture/src/yuyv.cpp — fixed-point BT.601 YUYV -> RGB, two pixels per step.
#include "capture/yuyv.h"

#include <algorithm>

namespace periscope::capture {
namespace {

// 16.16 fixed point: R = 1.164 (Y-16) + 1.596 (V-128), G = 1.164 (Y-16) - 0.813 (V-128) -
// 0.391 (U-128), B = 1.164 (Y-16) + 2.018 (U-128).
constexpr int kY = 76284, kRV = 104595, kGU = 25624, kGV = 53281, kBU = 132252;
constexpr int kRound = 1 << 15;

inline std::uint8_t clamp8(int v) {
  return static_cast<std::uint8_t>(std::clamp(v >> 16, 0, 255));
}

}  // namespace

void convertYuyvToRgb(const std::uint8_t* yuyv, std::size_t yuyv_stride, std::uint8_t* rgb,
                      std::size_t rgb_stride, int width_px, int height_px) {
  for (int y = 0; y < height_px; ++y) {
    const std::uint8_t* s = yuyv + static_cast<std::size_t>(y) * yuyv_stride;
    std::uint8_t* d = rgb + static_cast<std::size_t>(y) * rgb_stride;
    for (int x = 0; x < width_px; x += 2, s += 4, d += 6) {
      const int u = s[1] - 128, v = s[3] - 128;
      const int r = kRV * v + kRound, g = -kGU * u - kGV * v + kRound, b = kBU * u + kRound;
      // Like OpenCV, luminance below 16 (foot room) counts as black.
      const int y0 = kY * std::max(0, s[0] - 16), y1 = kY * std::max(0, s[2] - 16);
      d[0] = clamp8(y0 + r);
      d[1] = clamp8(y0 + g);
      d[2] = clamp8(y0 + b);
      d[3] = clamp8(y1 + r);
      d[4] = clamp8(y1 + g);
      d[5] = clamp8(y1 + b);
    }
  }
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
