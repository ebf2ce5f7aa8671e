// capture/src/yuyv.h — YUYV 4:2:2 (UVC cameras) to RGB8, BT.601 limited range (OpenCV's
// COLOR_YUV2RGB_YUYV: SIMD, split over OpenCV's worker threads). Writes into the caller's
// buffer, so it allocates nothing; any thread.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/stereo_frame.h"

namespace periscope::capture {

// `width_px` must be even. Strides in bytes.
void convertYuyvToRgb(const std::uint8_t* yuyv, std::size_t yuyv_stride, std::uint8_t* rgb,
                      std::size_t rgb_stride, int width_px, int height_px);

// Frame form: `out` becomes RGB8 of the same size (buffer reused); other fields are copied.
void convertYuyvToRgb(const core::StereoFrame& in, core::StereoFrame& out);

}  // namespace periscope::capture
