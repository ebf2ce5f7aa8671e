// core/stereo_frame.cpp — pixel format names for messages.
#include "core/stereo_frame.h"

namespace periscope::core {

const char* pixelFormatName(PixelFormat f) {
  switch (f) {
    case PixelFormat::kBgr8:
      return "BGR8";
    case PixelFormat::kRgb8:
      return "RGB8";
    case PixelFormat::kBgra8:
      return "BGRA8";
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kGray8:
      return "GRAY8";
  }
  return "unknown";
}

}  // namespace periscope::core
