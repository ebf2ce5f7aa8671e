// capture/capture_config.h — the [camera] section: which source, its geometry and options.
//
// Validated once by bindCaptureConfig (ranges, choices) and validate() (cross-field rules), before
// anything opens; the backends may then rely on the values.
#pragma once

#include <cstdint>
#include <string>

#include "core/config.h"

namespace periscope::capture {

// A V4L2 control the thesis tuned: leave the device's own setting, or switch it on or off.
enum class ControlSwitch { kLeave, kOn, kOff };
inline constexpr core::EnumNames<ControlSwitch, 3> kControlSwitchNames{
    {{"leave", ControlSwitch::kLeave}, {"on", ControlSwitch::kOn}, {"off", ControlSwitch::kOff}}};
enum class PixelFormat { kYuyv, kMjpg };
inline constexpr core::EnumNames<PixelFormat, 2> kPixelFormatNames{
    {{"yuyv", PixelFormat::kYuyv}, {"mjpg", PixelFormat::kMjpg}}};
// How a recording is played (camera.file.pacing).
enum class FilePacing {
  kRealtime,  // frames at their recorded intervals
  kFast,      // as fast as they decode, the newest wins
  kConsumer,  // every frame, each once the previous one was taken
};
inline constexpr core::EnumNames<FilePacing, 3> kFilePacingNames{
    {{"realtime", FilePacing::kRealtime},
     {"fast", FilePacing::kFast},
     {"consumer", FilePacing::kConsumer}}};
// Where frames come from (camera.source): every camera a command can open. Capture opens the
// uvc, pair, file and synthetic sources itself (open_source.h); network (the robot node's
// stream) and virtual (the simulated cell's camera) belong to the network and simcell parts,
// and app/'s camera registry opens all six.
enum class CameraSource { kVirtual, kUvc, kPair, kFile, kSynthetic, kNetwork };
inline constexpr core::EnumNames<CameraSource, 6> kCameraSourceNames{
    {{"virtual", CameraSource::kVirtual},
     {"uvc", CameraSource::kUvc},
     {"pair", CameraSource::kPair},
     {"file", CameraSource::kFile},
     {"synthetic", CameraSource::kSynthetic},
     {"network", CameraSource::kNetwork}}};

// Camera controls the thesis tuned (section 3.3.9). A negative value (or kLeave) leaves the
// device's own setting alone. Units are the V4L2 driver's own (Ovrvision: 0..255 for most).
struct UvcControls {
  ControlSwitch auto_exposure = ControlSwitch::kLeave;
  double exposure = -1;  // V4L2 exposure_absolute (100 µs units on UVC)
  double brightness = -1;
  double gamma = -1;
  double gain = -1;
  ControlSwitch auto_white_balance = ControlSwitch::kLeave;
  double white_balance_k = -1;  // colour temperature, kelvin
};

struct UvcConfig {
  std::string device = "/dev/video0";
  PixelFormat pixel_format = PixelFormat::kYuyv;
  bool convert_to_rgb = true;  // YUYV frames become RGB8 in the capture thread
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
  FilePacing pacing = FilePacing::kRealtime;
  bool loop = true;
};

struct SyntheticConfig {
  bool frame_code = true;  // draw the capture time and frame number as a block code per eye
  int code_cell_px = 10;
};

struct CaptureConfig {
  CameraSource source = CameraSource::kVirtual;
  int width_px = 1280;  // whole side-by-side frame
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
// Cross-field rules of [camera]: an even width (two eyes side by side), retry_initial_ms <=
// retry_max_ms, a file source's path, the devices of a uvc or pair source (two different ones).
void validate(const CaptureConfig& c, core::ConfigErrors& errors);

}  // namespace periscope::capture
