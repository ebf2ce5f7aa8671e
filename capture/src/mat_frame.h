// capture/src/mat_frame.h — copying between cv::Mat and StereoFrame (internal header).
#pragma once

#include <opencv2/core.hpp>

#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::capture::detail {

// Copies an 8-bit 1, 3 or 4 channel image (BGR order) into `frame` (GRAY8, BGR8, BGRA8),
// reusing its buffer. Returns false for any other image type.
bool copyMatToFrame(const cv::Mat& image, core::StereoFrame& frame);

// A Mat header over the frame's pixels (no copy); YUYV frames are CV_8UC2.
cv::Mat frameAsMat(core::StereoFrame& frame);
cv::Mat frameAsMat(const core::StereoFrame& frame);

// Converts any frame to a BGR8 image in `out` (reusing its buffer).
void frameToBgr(const core::StereoFrame& frame, cv::Mat& out);

}  // namespace periscope::capture::detail
