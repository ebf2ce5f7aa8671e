// renderer/openxr/xr_eye_mapping.cpp — eye views to undistorted lenses and layer poses.
#include "renderer/xr_eye_mapping.h"

#include <cmath>

namespace periscope::renderer {

EyeLens undistortedEyeLens(const XrEyeView& v, int eye, int eye_w_px, int eye_h_px) {
  // Units: the "screen" is the plane at z = 1, so metres are tangents. lensRay() gives
  // (screen - centre) with y down; the top row is at tangent -tan(up), the left column at
  // tan(left) (negative for a normal view).
  const double tan_l = std::tan(v.angle_left_rad), tan_r = std::tan(v.angle_right_rad);
  const double tan_u = std::tan(v.angle_up_rad), tan_d = std::tan(v.angle_down_rad);
  EyeLens lens;
  lens.viewport_x0_px = eye * eye_w_px;
  lens.viewport_w_px = eye_w_px;
  lens.viewport_h_px = eye_h_px;
  lens.viewport_m = Eigen::Vector2d(tan_r - tan_l, tan_u - tan_d);
  lens.center_m = Eigen::Vector2d(-tan_l, tan_u);
  lens.warp_scale_m = 1.0;
  lens.eye_to_screen_m = 1.0;
  lens.k = {0, 0, 0, 1};
  lens.aberration = {1, 1, 1};
  return lens;
}

Eigen::Matrix3d opticalFromXr(const Eigen::Matrix3d& R_xr) {
  const Eigen::Matrix3d F = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return F * R_xr * F;
}

XrEyeView capturePoseView(const XrEyeView& eye, const Eigen::Matrix3d& delta_R_opt) {
  // ray_captured = delta_R * ray_desired: the captured view's axes in the desired eye's frame
  // are R_desired_captured = delta_R^T (optical), the same flip back to OpenXR axes.
  XrEyeView out = eye;
  const Eigen::Matrix3d R_eye_captured = opticalFromXr(delta_R_opt.transpose());
  out.pose.orientation =
      Eigen::Quaterniond(eye.pose.orientation.toRotationMatrix() * R_eye_captured).normalized();
  return out;
}

std::array<Eigen::Matrix3d, 2> xrEyeRotations(const XrFrame& frame,
                                              const Eigen::Matrix3d& delta_R_opt,
                                              bool capture_pose_layer,
                                              std::array<XrEyeView, 2>& layer_eyes) {
  std::array<Eigen::Matrix3d, 2> eye_delta;
  layer_eyes = frame.eyes;
  for (std::size_t e = 0; e < 2; ++e) {
    const Eigen::Matrix3d R_head_eye =
        frame.head ? (frame.head->orientation.conjugate() * frame.eyes[e].pose.orientation)
                         .toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
    if (capture_pose_layer) {
      eye_delta[e] = opticalFromXr(R_head_eye);
      layer_eyes[e] = capturePoseView(frame.eyes[e], delta_R_opt);
    } else {
      eye_delta[e] = delta_R_opt * opticalFromXr(R_head_eye);
    }
  }
  return eye_delta;
}

}  // namespace periscope::renderer
