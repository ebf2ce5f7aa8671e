// simcell/src/virtual_camera.cpp — per-pixel ray cast of the cell for both eyes.
#include "simcell/virtual_camera.h"

#include <algorithm>
#include <cmath>
#include <thread>

namespace periscope::simcell {

std::vector<Eigen::Vector3f> pixelRays(const core::CameraIntrinsics& cam, int width_px,
                                       int height_px) {
  std::vector<Eigen::Vector3f> rays(static_cast<std::size_t>(width_px) * height_px,
                                    Eigen::Vector3f::Zero());
  for (int y = 0; y < std::min(height_px, cam.height_px); ++y) {
    for (int x = 0; x < std::min(width_px, cam.width_px); ++x) {
      if (auto ray = core::unprojectPixel(cam, Eigen::Vector2d(x, y))) {
        rays[static_cast<std::size_t>(y) * width_px + x] = ray->cast<float>();
      }
    }
  }
  return rays;
}

VirtualCamera::VirtualCamera(const core::StereoCalibration& calibration, Scene scene)
    : scene_(std::move(scene)),
      width_px_(calibration.left.intrinsics.width_px),
      height_px_(calibration.left.intrinsics.height_px),
      baseline_mm_(std::abs(calibration.right_from_left_mm.x())) {
  const core::EyeCamera* eyes[2] = {&calibration.left, &calibration.right};
  for (int e = 0; e < 2; ++e) {
    rays_[e] = pixelRays(eyes[e]->intrinsics, width_px_, height_px_);
    // A rectified eye looks along the rectified frame; its raw camera is rotated from it.
    R_cam_eye_[e] = eyes[e]->R_rect_cam.transpose();
  }
}

void VirtualCamera::renderRows(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out,
                               int row_begin, int row_end) const {
  for (int e = 0; e < 2; ++e) {
    const Eigen::Vector3d eye_offset(e == 0 ? -0.5 * baseline_mm_ : 0.5 * baseline_mm_, 0, 0);
    const Eigen::Vector3d origin = T_base_cam * eye_offset;
    const Eigen::Matrix3f R = (T_base_cam.linear() * R_cam_eye_[e]).cast<float>();
    for (int y = row_begin; y < row_end; ++y) {
      std::uint8_t* px = out.row(y) + static_cast<std::size_t>(e) * width_px_ * 3;
      const Eigen::Vector3f* ray = rays_[e].data() + static_cast<std::size_t>(y) * width_px_;
      for (int x = 0; x < width_px_; ++x, px += 3) {
        if (ray[x].z() == 0) {
          px[0] = px[1] = px[2] = 0;
          continue;
        }
        const Eigen::Vector3d d = (R * ray[x]).cast<double>();
        const auto hit = traceRay(scene_, origin, d);
        const Rgb c = hit ? hit->colour : skyColour(d);
        const auto to8 = [](float v) {
          return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
        };
        px[0] = to8(c.b);
        px[1] = to8(c.g);
        px[2] = to8(c.r);
      }
    }
  }
}

void VirtualCamera::render(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out,
                           int threads) const {
  out.resize(2 * width_px_, height_px_, core::PixelFormat::kBgr8);
  if (threads <= 1) {
    renderRows(T_base_cam, out, 0, height_px_);
    return;
  }
  std::vector<std::jthread> workers;
  const int per = (height_px_ + threads - 1) / threads;
  for (int t = 1; t < threads; ++t) {
    const int b = t * per, e = std::min(height_px_, b + per);
    if (b < e) workers.emplace_back([&, b, e] { renderRows(T_base_cam, out, b, e); });
  }
  renderRows(T_base_cam, out, 0, std::min(height_px_, per));
}

}  // namespace periscope::simcell
