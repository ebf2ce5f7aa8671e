// simcell/include/simcell/virtual_camera.h — the simulated cell's stereo camera: ray-casts the scene from
// the camera's pose through the core camera model into a side-by-side StereoFrame.
//
// Thread: one owner (the virtual camera's capture thread). Construction precomputes one ray per
// pixel (unprojectPixel through each eye's calibration), so render() only rotates rays and
// intersects: no allocation after the first frame.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "simcell/scene.h"
#include "core/camera_model.h"
#include "core/stereo_frame.h"

namespace periscope::simcell {

// One unit ray per pixel of a w x h image (row-major) through `camera` (core::unprojectPixel), in
// the camera's ray frame; zero where the model has no ray. The CPU and GL cells share it.
std::vector<Eigen::Vector3f> pixelRays(const core::CameraIntrinsics& camera, int width_px,
                                       int height_px);

class VirtualCamera {
 public:
  VirtualCamera(const core::StereoCalibration& calibration, Scene scene);

  // T_base_cam: the rig's optical centre (midway between the eyes) in the robot base frame,
  // OpenCV optical axes (x right, y down, z forward), translation in mm. Each eye sits at
  // ∓ baseline/2 along x. Writes BGR8, left eye in the left half. `threads` > 1 splits the rows
  // over threads started for this frame (a cost the camera thread pays, never the render loop).
  void render(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out, int threads = 1) const;

  int eyeWidthPx() const { return width_px_; }
  int heightPx() const { return height_px_; }

 private:
  void renderRows(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out, int row_begin,
                  int row_end) const;
  Scene scene_;
  int width_px_, height_px_;
  double baseline_mm_;
  std::vector<Eigen::Vector3f> rays_[2];  // per eye, row-major; zero where a pixel has no ray
  Eigen::Matrix3d R_cam_eye_[2];          // eye ray frame -> rig frame (inverse rectification)
};

}  // namespace periscope::simcell
