// renderer/offline_render.h — the offline renderer behind `periscope render`: recorded
// side-by-side frames through the lens pre-distortion, headless on the GPU path or with the CPU
// reference, each display image handed on and optionally compared with another set by PSNR.
//
// The engine knows no files: frames come in through OfflineFrames, display images go out
// through OfflineSink, and the frames to compare with come through OfflineReference (app feeds
// them from capture's frame files, capture/frame_files.h). Errors are values naming the option,
// the frame and what failed.
// Threads: one thread, which owns the headless GL context while renderOffline() runs.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <iosfwd>
#include <limits>
#include <string>
#include <utility>

#include "core/camera_model.h"
#include "core/result.h"
#include "core/stereo_frame.h"
#include "renderer/distortion_map.h"
#include "renderer/lens_model.h"
#include "renderer/renderer_config.h"

namespace periscope::renderer {

// What the command line and the configuration ask of one render.
struct OfflineRenderOptions {
  HmdConfig hmd;             // the lens profile and its overrides
  RendererConfig renderer;   // shaders, upload buffers, lens table, mesh, alignment, edge fade
  std::string display_size;  // "WIDTHxHEIGHT" (even width) in place of the profile's; empty: its
  std::string rotation;      // reprojection "yaw,pitch,roll" in degrees; empty: none
  bool reference = false;    // the CPU reference (double precision) instead of the GPU
  int max_frames = 0;        // 0: every frame of the input
  double min_psnr_db = 40;   // with a reference set: frames below are counted
};

// "yaw,pitch,roll" in degrees, each within -180..180; empty: all 0. Errors name --rotation.
core::Result<std::array<double, 3>> parseViewRotationDeg(const std::string& text);
// "WIDTHxHEIGHT", even width, at most 16384 a side. Errors name --display-size.
core::Result<std::pair<int, int>> parseDisplaySize(const std::string& text);

// What the options resolve to before any frame is read.
struct OfflinePlan {
  HmdProfile profile;
  ViewOptions view;
  DistortionSetup setup;  // frame_w_px x frame_h_px is the input size the camera model needs
};
// The camera model is asked for once the options have passed their own checks (profile, display
// size, rotation), so a bad option is reported before a calibration file is read.
using CameraModelLoader = std::function<core::Result<core::StereoCalibration>()>;
core::Result<OfflinePlan> planOfflineRender(const OfflineRenderOptions& options,
                                            const CameraModelLoader& camera_model);

// Where the frames come from.
class OfflineFrames {
 public:
  virtual ~OfflineFrames() = default;
  // The next frame into `frame`; false at the end. Errors name the file and the frame.
  virtual core::Result<bool> next(core::StereoFrame& frame) = 0;
  // How an error about frame `index` names it ("input frame 3 (in/0003.png)").
  virtual std::string describe(int index) const = 0;
  // After the end: why the input stopped short of its length; empty if it did not.
  virtual std::string truncation() const = 0;
  virtual std::string name() const = 0;  // "input 'frames/%04d.png'"
};

// One rendered frame's timings (frames.csv's upload_ms, draw_ms, gpu_ms; gpu_ms -1: none yet).
struct OfflineFrameStats {
  int index = 0;
  double upload_ms = 0, draw_ms = 0, gpu_ms = -1;
};

// What becomes of each display image.
class OfflineSink {
 public:
  virtual ~OfflineSink() = default;
  // `display` is RGB8, display size. An error stops the render.
  virtual core::Status write(int index, const core::StereoFrame& display) = 0;
  virtual void record(const OfflineFrameStats& stats) = 0;
};

// The frames to compare with, by index.
class OfflineReference {
 public:
  virtual ~OfflineReference() = default;
  // Error: the frame is missing or unreadable (named with its file).
  virtual core::Status frame(int index, core::StereoFrame& out) = 0;
  virtual std::string describe(int index) const = 0;  // "frame 3 (ref/frame_0003.png)"
};

// What the frames added up to.
struct OfflineTally {
  int count = 0;
  int below = 0;                                                 // frames under min_psnr_db
  double min_psnr_db = std::numeric_limits<double>::infinity();  // of the compared frames
  double elapsed_s = 0;
  std::string truncation;  // why the input stopped short; empty if it did not
  double gpu_ms_sum = 0;
  int gpu_ms_count = 0;  // GPU path: timer-query results collected
};

// Reads, draws, hands on and compares every frame (up to max_frames), printing each compared
// frame's "frame N psnr_db X" line (" BELOW" under the threshold) to `report`. `compare` may be
// null. Stops early, with what it has, when core::stopRequested(). Errors: GL (the GPU path),
// the first frame that cannot be read, drawn, handed on or compared, or no frame at all.
core::Result<OfflineTally> renderOffline(const OfflinePlan& plan,
                                         const OfflineRenderOptions& options, OfflineFrames& frames,
                                         OfflineSink& sink, OfflineReference* compare,
                                         std::ostream& report);

// The closing lines: frames, size, profile, path and rate; the GPU's ms/frame; with a
// comparison the lowest PSNR and the frames below.
void writeOfflineSummary(std::ostream& out, const OfflinePlan& plan,
                         const OfflineRenderOptions& options, const OfflineTally& tally,
                         bool compared);

}  // namespace periscope::renderer
