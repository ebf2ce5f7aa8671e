// capture/uvc/uvc_source.h — one V4L2 (UVC) device through OpenCV's CAP_V4L2, e.g. the Ovrvision
// delivering both eyes side by side.
//
// Implemented features:
//  [x] requested size, rate and pixel format (YUYV raw, converted to RGB8 here unless asked
//      not to; MJPG decoded by OpenCV to BGR8)
//  [x] controls: auto exposure, exposure, brightness, gamma, gain, auto white balance, white
//      balance temperature; each reports whether the device accepted it and what it reads back
//      (SourceStatus::detail); a refused control is a warning, not a failure
//  [x] capture_ns from the V4L2 buffer timestamp (CLOCK_MONOTONIC on UVC) when it is plausible,
//      else the arrival time
//  [x] a missing or unopenable device, or one that stops delivering, is kNoSignal with the
//      reason, reopened with backoff (unplug and replug recovers)
//  [ ] tested against a real camera: none exists on the build machine; only the no-device and
//      not-a-device paths are tested
#pragma once

#include <memory>
#include <string>

#include "capture/capture_config.h"
#include "core/result.h"
#include "core/stereo_source.h"

namespace periscope::capture {

struct UvcSourceOptions {
  std::string device = "/dev/video0";
  int width_px = 1280;
  int height_px = 480;
  double fps_hz = 60;
  bool mjpg = false;  // false: YUYV
  bool convert_to_rgb = true;
  UvcControls controls;
  int retry_initial_ms = 250;
  int retry_max_ms = 4000;
};

// Errors: an empty device path or a non-positive size. A device that does not exist is not an
// error here: the source reports no signal and retries.
core::Result<std::unique_ptr<core::StereoSource>> makeUvcSource(const UvcSourceOptions& options);

}  // namespace periscope::capture
