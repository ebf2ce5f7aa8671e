// renderer/image.h — a plain RGB8 image (renderer output, read-back, CPU reference) and PSNR.
#pragma once

#include <cstdint>
#include <vector>

#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::renderer {

struct RgbImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> rgb;  // row-major, row 0 at the top, R G B

  void resize(int w, int h) {
    width_px = w;
    height_px = h;
    rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  }
  std::uint8_t* at(int x, int y) {
    return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
                         static_cast<std::size_t>(x)) *
                            3;
  }
  const std::uint8_t* at(int x, int y) const {
    return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
                         static_cast<std::size_t>(x)) *
                            3;
  }
};

// Peak signal-to-noise ratio over all channels, dB (8-bit peak); +infinity for identical
// images. Errors if the sizes differ.
core::Result<double> psnrDb(const RgbImage& a, const RgbImage& b);

// One pixel of a frame as RGB (the CPU reference's reader and the YUYV convention the shader
// mirrors: BT.601 limited range, as cv::COLOR_YUV2RGB_YUYV).
void framePixelRgb(const core::StereoFrame& frame, int x, int y, double rgb[3]);

}  // namespace periscope::renderer
