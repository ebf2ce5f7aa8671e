// capture/capture_config.cpp — keys, ranges and docs of the [camera] section.
#include "capture/capture_config.h"

namespace periscope::capture {

void bindCaptureConfig(core::ConfigBinder& b, CaptureConfig& c) {
  b.choice("source", c.source, kCameraSourceNames,
           "Where frames come from, for every command: the simulated cell's camera, filmed from "
           "the arm's pose (run, robot-node; [run] virtual_camera_*), one UVC device (Ovrvision, "
           "side by side), a pair of cameras, a recording, a moving test pattern with a "
           "machine-readable frame code, or the robot node over the network ([network], "
           "`periscope robot-node`)");
  b.value("width_px", c.width_px, {2, 8192}, "Width of the whole side-by-side frame (both eyes)");
  b.value("height_px", c.height_px, {1, 8192}, "Frame height");
  b.value("fps_hz", c.fps_hz, {1, 500},
          "Frame rate asked of the device; the synthetic source's rate; a recording's rate when "
          "it has no timestamps");
  b.value("retry_initial_ms", c.retry_initial_ms, {10, 60000},
          "First wait before reopening a failed device or file; doubles on each failure");
  b.value("retry_max_ms", c.retry_max_ms, {10, 600000}, "Longest wait between reopen attempts");
  b.value("calibration_file", c.calibration_file,
          "Stereo calibration: OpenCV YAML from `periscope calibrate`, or an Ovrvision Pro "
          "ovrvisionpro_conf.xml; empty = approximate Ovrvision model");

  auto uvc = b.section("uvc", "One V4L2 device delivering both eyes side by side");
  uvc.value("device", c.uvc.device, "V4L2 device path");
  uvc.choice("pixel_format", c.uvc.pixel_format, kPixelFormatNames,
             "Pixel format asked of the device");
  uvc.value("convert_to_rgb", c.uvc.convert_to_rgb,
            "Convert YUYV to RGB8 in the capture thread (false: deliver YUYV)");
  auto ctl =
      uvc.section("controls", "Camera controls; negative or \"leave\" keeps the device's own");
  ctl.choice("auto_exposure", c.uvc.controls.auto_exposure, kControlSwitchNames, "Auto exposure");
  ctl.value("exposure", c.uvc.controls.exposure, {-1, 1e6}, "Exposure (driver units; UVC: 100 us)");
  ctl.value("brightness", c.uvc.controls.brightness, {-1, 1e6}, "Brightness (driver units)");
  ctl.value("gamma", c.uvc.controls.gamma, {-1, 1e6}, "Gamma (driver units)");
  ctl.value("gain", c.uvc.controls.gain, {-1, 1e6}, "Gain (driver units)");
  ctl.choice("auto_white_balance", c.uvc.controls.auto_white_balance, kControlSwitchNames,
             "Automatic white balance");
  ctl.value("white_balance_k", c.uvc.controls.white_balance_k, {-1, 20000},
            "White balance colour temperature in kelvin");

  auto pair = b.section("pair", "Two cameras, one per eye, paired by nearest capture time");
  pair.value("left_device", c.pair.left_device, "Left eye V4L2 device");
  pair.value("right_device", c.pair.right_device, "Right eye V4L2 device");
  pair.value("max_skew_ms", c.pair.max_skew_ms, {0.1, 1000},
             "Largest capture-time difference allowed within a pair");

  auto file = b.section("file", "A recording: video file, image folder or printf pattern");
  file.value("path", c.file.path, "Recording to play (required when source = \"file\")");
  file.value("timestamps_csv", c.file.timestamps_csv,
             "CSV with a capture_ns column, one row per frame; empty = <path>.timestamps.csv (a "
             "folder: <folder>/timestamps.csv) when it exists");
  file.choice("pacing", c.file.pacing, kFilePacingNames,
              "realtime: frames at their recorded intervals; fast: as fast as they decode (the "
              "newest wins); consumer: every frame, each once the previous one was taken (for "
              "record and calibrate, never the headset)");
  file.value("loop", c.file.loop, "Start again at the end (false: stop with state 'ended')");

  auto syn = b.section("synthetic", "Moving test pattern with per-eye labels");
  syn.value("frame_code", c.synthetic.frame_code,
            "Draw capture time and frame number as a block code in each eye (end-to-end latency)");
  syn.value("code_cell_px", c.synthetic.code_cell_px, {4, 64}, "Cell size of the frame code");
}

void validate(const CaptureConfig& c, core::ConfigErrors& errors) {
  errors.require(c.width_px % 2 == 0, "camera.width_px",
                 std::to_string(c.width_px) + ": must be even (two eyes side by side)");
  errors.require(c.retry_initial_ms <= c.retry_max_ms, "camera.retry_max_ms",
                 std::to_string(c.retry_max_ms) + " is below camera.retry_initial_ms (" +
                     std::to_string(c.retry_initial_ms) + ")");
  switch (c.source) {
    case CameraSource::kFile:
      errors.require(!c.file.path.empty(), "camera.file.path",
                     "is empty but camera.source = \"file\"");
      break;
    case CameraSource::kUvc:
      errors.require(!c.uvc.device.empty(), "camera.uvc.device",
                     "is empty but camera.source = \"uvc\"");
      break;
    case CameraSource::kPair:
      errors.require(!c.pair.left_device.empty(), "camera.pair.left_device",
                     "is empty but camera.source = \"pair\"");
      errors.require(!c.pair.right_device.empty(), "camera.pair.right_device",
                     "is empty but camera.source = \"pair\"");
      errors.require(c.pair.left_device.empty() || c.pair.left_device != c.pair.right_device,
                     "camera.pair.right_device",
                     "'" + c.pair.right_device + "' is camera.pair.left_device too (one per eye)");
      break;
    case CameraSource::kSynthetic:
    case CameraSource::kNetwork:
    case CameraSource::kVirtual:
      break;
  }
}

}  // namespace periscope::capture
