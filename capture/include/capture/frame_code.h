// capture/frame_code.h — a machine-readable block code carrying a frame's capture time and
// number, drawn into each eye so a read-back of the display names the exact capture it shows.
//
// Layout (cells are square, `cell_px` wide): a white quiet zone 2 cells wide, a black border 1
// cell wide, and inside it 16 x 7 data cells (black = 1) holding, row-major and MSB first, the
// capture time (64 bits, big-endian), the frame number (32 bits) and a CRC-16/CCITT of those
// 12 bytes. The whole block is 22 x 13 cells (220 x 130 px at 10 px), centred on each eye at
// (center_x, center_y) of that eye, where lens distortion is mildest.
//
// The decoder finds every black-bordered quadrilateral with the block's proportions, maps the
// cell grid through the homography of its four corners, thresholds each cell halfway between
// the border's black and the quiet zone's white, and keeps the blocks whose CRC matches. It
// tolerates mild scaling, blur and barrel distortion; it assumes the image is upright.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::capture {

struct FrameCode {
  core::TimestampNs capture_ns = 0;
  std::uint32_t frame_number = 0;
  bool operator==(const FrameCode&) const = default;
};

struct FrameCodeLayout {
  int cell_px = 10;       // even, >= 4; 8 or more survives a display's resampling
  double center_x = 0.5;  // block centre, as a fraction of the eye's width
  double center_y = 0.5;  // and height
};

constexpr int kFrameCodeDataColumns = 16;
constexpr int kFrameCodeDataRows = 7;
constexpr int kFrameCodeBlockColumns = kFrameCodeDataColumns + 6;  // quiet 2 + border 1, each side
constexpr int kFrameCodeBlockRows = kFrameCodeDataRows + 6;

// Draws the block into both eyes of `frame` (any PixelFormat). Allocation-free. Fails, drawing
// nothing, if the block does not fit in an eye or cell_px is odd or below 4.
core::Status drawFrameCode(core::StereoFrame& frame, const FrameCode& code,
                           const FrameCodeLayout& layout = {});

// A read-only image to search: 1 (gray), 3 (BGR or RGB) or 4 (BGRA/RGBA) bytes per pixel, or
// 2 for YUYV (luminance in every even byte).
struct ImageView {
  const std::uint8_t* data = nullptr;
  int width_px = 0;
  int height_px = 0;
  std::size_t stride_bytes = 0;
  int bytes_per_pixel = 3;
};
ImageView viewOf(const core::StereoFrame& frame);

struct FoundFrameCode {
  FrameCode code;
  double center_x_px = 0;  // block centre in the searched image
  double center_y_px = 0;
};

// Every valid block in the image, left to right (a side-by-side frame gives two).
std::vector<FoundFrameCode> findFrameCodes(const ImageView& image);

}  // namespace periscope::capture
