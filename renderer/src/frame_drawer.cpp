// renderer/src/frame_drawer.cpp — the render loops' distortion pass, made to the frame's geometry.
#include "renderer/frame_drawer.h"

namespace periscope::renderer {

FrameDrawer::FrameDrawer(DistortionSetup setup, const GpuRendererOptions& options,
                         const core::StereoCalibration& calibration)
    : setup_(std::move(setup)), options_(options), calibration_(calibration) {}

core::Status FrameDrawer::prepare(const core::StereoFrame& frame) {
  if (gpu_ && gpu_w_px_ == frame.width_px && gpu_h_px_ == frame.height_px &&
      gpu_format_ == frame.format)
    return {};
  // First frame, or the source changed geometry: the mapping's frame size follows it.
  setup_.frame_w_px = frame.width_px;
  setup_.frame_h_px = frame.height_px;
  auto made = DistortionRenderer::create(setup_, frame.format, options_);
  if (!made) return made.error();
  gpu_ = std::move(*made);
  gpu_w_px_ = frame.width_px;
  gpu_h_px_ = frame.height_px;
  gpu_format_ = frame.format;
  return {};
}

core::Status FrameDrawer::upload(const core::StereoFrame& frame) {
  if (!gpu_) return core::Error{"frame upload: no GPU pass (prepare first)"};
  return gpu_->upload(frame);
}

void FrameDrawer::replaceSetup(const DistortionSetup& setup) {
  setup_ = setup;
  gpu_.reset();
}

core::Status FrameDrawer::applySetup() {
  if (!gpu_) return {};
  return gpu_->setMapping(setup_);
}

void FrameDrawer::draw(const std::array<Eigen::Matrix3d, 2>& eye_delta_R,
                       const std::array<double, 2>& alignment_deg) {
  if (!gpu_) return;
  gpu_->setEyeRotations(composeEyeRotation(calibration_.left, eye_delta_R[0], alignment_deg[0]),
                        composeEyeRotation(calibration_.right, eye_delta_R[1], alignment_deg[1]));
  gpu_->draw();
}

}  // namespace periscope::renderer
