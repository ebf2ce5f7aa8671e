// capture/synthetic/synthetic_source.h — moving test pattern, no hardware: the null backend for
// tests, benchmarks and end-to-end latency.
//
// Implemented features:
//  [x] colour bars drifting one bar per second, a 40 px grid, per-eye labels ("L", "R")
//  [x] the capture time and frame number as a frame code block in each eye (frame_code.h)
//  [x] paced at fps_hz on core::Clock; capture_ns = the moment the frame was drawn
//  [x] BGR8 (default), RGB8, BGRA8, GRAY8 or YUYV
#pragma once

#include <memory>

#include "capture/frame_code.h"
#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct SyntheticOptions {
  int width_px = 1280;  // both eyes
  int height_px = 480;
  double fps_hz = 60;  // 0: as fast as it draws
  core::PixelFormat format = core::PixelFormat::kBgr8;
  bool frame_code = true;
  FrameCodeLayout code_layout;
};

// Draws one pattern frame (the source calls this per frame; so can tests and the virtual
// camera). Allocation-free once `frame` has its size.
void drawSyntheticFrame(core::StereoFrame& frame, const SyntheticOptions& options,
                        std::uint32_t frame_number, core::TimestampNs capture_ns);

// Errors: odd width, a frame code that does not fit, a non-positive size.
core::Result<std::unique_ptr<core::StereoSource>> makeSyntheticSource(
    const SyntheticOptions& options);

}  // namespace periscope::capture
