// renderer/frame_drawer.h — the camera frame on the GPU for a render loop: the distortion pass
// (re)made for the frame's size and format, the newest frame uploaded, both eyes drawn turned
// by the reprojection.
//
// Threads: the thread whose GL context is current (the Surface's or the OpenXR session's).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "core/camera_model.h"
#include "core/result.h"
#include "core/stereo_frame.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/frame_timing.h"

namespace periscope::renderer {

class FrameDrawer {
 public:
  // `calibration` outlives the drawer. Nothing touches GL until the first prepare().
  FrameDrawer(DistortionSetup setup, const GpuRendererOptions& options,
              const core::StereoCalibration& calibration);

  // The GPU pass exists (the last prepare() made it and no replaceSetup() dropped it since).
  bool ready() const { return gpu_ != nullptr; }
  // Makes the GPU pass for `frame`'s size and format if there is none or the source changed
  // geometry. Errors (shader, GL) end the loop.
  core::Status prepare(const core::StereoFrame& frame);
  // Streams the frame (after prepare). An error means this frame is not shown; the caller logs
  // it (once per distinct message) and goes on.
  core::Status upload(const core::StereoFrame& frame);

  // A new mapping (lens tuning): the GPU pass is made again by the next prepare().
  void replaceSetup(const DistortionSetup& setup);
  // The mapping, to edit in place (an OpenXR field of view changed the eyes' lenses); then
  // applySetup() gives it to the existing GPU pass (sizes unchanged).
  DistortionSetup& setup() { return setup_; }
  core::Status applySetup();

  // Both eyes into the bound framebuffer: eye e shows the camera turned by eye_delta_R[e]
  // (ray_captured = delta_R * ray_desired, optical frame) and its alignment (degrees).
  void draw(const std::array<Eigen::Matrix3d, 2>& eye_delta_R,
            const std::array<double, 2>& alignment_deg);
  // The last upload + draw's timing (no GPU pass yet: a zero timing).
  FrameTiming& timing() { return gpu_ ? gpu_->timing() : no_gpu_timing_; }
  void pollGpuTiming() {
    if (gpu_) gpu_->pollGpuTiming();
  }

 private:
  DistortionSetup setup_;
  GpuRendererOptions options_;
  const core::StereoCalibration& calibration_;
  std::unique_ptr<DistortionRenderer> gpu_;
  int gpu_w_px_ = 0, gpu_h_px_ = 0;
  core::PixelFormat gpu_format_ = core::PixelFormat::kBgr8;
  FrameTiming no_gpu_timing_;
};

}  // namespace periscope::renderer
