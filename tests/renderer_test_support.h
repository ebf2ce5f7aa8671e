// tests/renderer_test_support.h — what the renderer's test programs share: a small camera.
#pragma once

#include "core/camera_model.h"

namespace periscope::test {

// The approximate Ovrvision camera at a quarter of its size (160x120 per eye), so tests are fast.
inline core::StereoCalibration smallCalibration() {
  core::StereoCalibration s = core::approximateOvrvisionCalibration();
  for (auto* eye : {&s.left, &s.right}) {
    auto& c = eye->intrinsics;
    c.width_px = 160;
    c.height_px = 120;
    c.fx_px = c.fy_px = 100;
    c.cx_px = 79.5;
    c.cy_px = 59.5;
  }
  return s;
}

}  // namespace periscope::test
