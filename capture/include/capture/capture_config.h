// capture/capture_config.h — the [camera] section: which source, its geometry and options.
//
// Validated once by bindCaptureConfig (ranges, choices); the factories in open_source.h check
// the remaining cross-field rules and then the backends may rely on the values.
#pragma once

#include <cstdint>
#include <string>

#include "core/config.h"

namespace periscope::capture {

// Camera controls the thesis tuned (section 3.3.9). A negative value (or "leave") leaves the
// device's own setting alone. Units are the V4L2 driver's own (Ovrvision: 0..255 for most).
struct UvcControls {
  std::string auto_exposure = "leave";  // leave | on | off
  double exposure = -1;                 // V4L2 exposure_absolute (100 µs units on UVC)
  double brightness = -1;
  double gamma = -1;
  double gain = -1;
  std::string auto_white_balance = "leave";  // leave | on | off
  double white_balance_k = -1;               // colour temperature, kelvin
};

struct UvcConfig {
  std::string device = "/dev/video0";
  std::string pixel_format = "yuyv";  // yuyv | mjpg
  bool convert_to_rgb = true;         // YUYV frames become RGB8 in the capture thread
  UvcControls controls;
};

struct PairConfig {
  std::string left_device = "/dev/video0";
  std::string right_device = "/dev/video1";
  double max_skew_ms = 8;  // pairs further apart than this are not formed
};

struct FileConfig {
  std::string path = "";  // video file (any FFmpeg container), image folder, or %d pattern
  std::string timestamps_csv = "";  // sidecar with a capture_ns column; "" = <path>.csv if present
  std::string pacing = "realtime";  // realtime | fast | consumer
  bool loop = true;
};

struct SyntheticConfig {
  bool frame_code = true;  // draw the capture time and frame number as a block code per eye
  int code_cell_px = 10;
};

struct CaptureConfig {
  std::string source = "synthetic";  // uvc | pair | file | synthetic | network
  int width_px = 1280;               // whole side-by-side frame
  int height_px = 480;
  double fps_hz = 60;
  int retry_initial_ms = 250;
  int retry_max_ms = 4000;
  std::string calibration_file = "";  // OpenCV YAML (periscope calibrate) or ovrvisionpro_conf.xml
  UvcConfig uvc;
  PairConfig pair;
  FileConfig file;
  SyntheticConfig synthetic;
};

void bindCaptureConfig(core::ConfigBinder& b, CaptureConfig& c);

}  // namespace periscope::capture
