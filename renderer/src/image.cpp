// renderer/src/image.cpp — PSNR and reading one frame pixel as RGB.
#include "renderer/image.h"

#include <cmath>
#include <limits>
#include <string>

namespace periscope::renderer {

core::Result<double> psnrDb(const RgbImage& a, const RgbImage& b) {
  if (a.width_px != b.width_px || a.height_px != b.height_px || a.rgb.size() != b.rgb.size())
    return core::Error{"cannot compare a " + std::to_string(a.width_px) + "x" +
                       std::to_string(a.height_px) + " image with a " + std::to_string(b.width_px) +
                       "x" + std::to_string(b.height_px) + " one"};
  if (a.rgb.empty()) return core::Error{"cannot compare empty images"};
  double sum_sq = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = static_cast<double>(a.rgb[i]) - static_cast<double>(b.rgb[i]);
    sum_sq += d * d;
  }
  if (sum_sq == 0) return std::numeric_limits<double>::infinity();
  const double mse = sum_sq / static_cast<double>(a.rgb.size());
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

void framePixelRgb(const core::StereoFrame& frame, int x, int y, double rgb[3]) {
  const std::uint8_t* row = frame.row(y);
  switch (frame.format) {
    case core::PixelFormat::kRgb8: {
      const std::uint8_t* p = row + 3 * x;
      rgb[0] = p[0], rgb[1] = p[1], rgb[2] = p[2];
      return;
    }
    case core::PixelFormat::kBgr8:
    case core::PixelFormat::kBgra8: {
      const std::uint8_t* p = row + core::bytesPerPixel(frame.format) * x;
      rgb[0] = p[2], rgb[1] = p[1], rgb[2] = p[0];
      return;
    }
    case core::PixelFormat::kGray8:
      rgb[0] = rgb[1] = rgb[2] = row[x];
      return;
    case core::PixelFormat::kYuyv: {
      // Y0 U Y1 V per pixel pair; BT.601 limited range (the shader yuyv_to_rgb.frag mirrors it).
      const std::uint8_t* pair = row + 4 * (x / 2);
      const double luma = 1.164 * (static_cast<double>(x % 2 == 0 ? pair[0] : pair[2]) - 16.0);
      const double u = static_cast<double>(pair[1]) - 128.0;
      const double v = static_cast<double>(pair[3]) - 128.0;
      rgb[0] = std::fmin(255.0, std::fmax(0.0, luma + 1.596 * v));
      rgb[1] = std::fmin(255.0, std::fmax(0.0, luma - 0.813 * v - 0.391 * u));
      rgb[2] = std::fmin(255.0, std::fmax(0.0, luma + 2.018 * u));
      return;
    }
  }
  rgb[0] = rgb[1] = rgb[2] = 0;
}

}  // namespace periscope::renderer
