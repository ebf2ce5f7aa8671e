// renderer/xr_eye_mapping.h — OpenXR eye views as Periscope's undistorted eye geometry.
//
// The runtime corrects the headset's lens, so each eye's half of the swapchain is a plain
// pinhole view with the asymmetric field of view xrLocateViews gives: an EyeLens with no
// distortion whose pixels map to the view's tangents. Rotations convert between OpenXR's eye
// frame (x right, y up, z back) and the optical frame the renderer uses (x right, y down, z
// forward): both are the same flip F = diag(1, -1, -1).
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "renderer/lens_model.h"
#include "renderer/xr_display.h"

namespace periscope::renderer {

// Eye `eye` (0 left, 1 right) of a side-by-side swapchain, each half eye_w_px x eye_h_px:
// lensRay() of a pixel gives that pixel's ray tangents within the view's field of view.
EyeLens undistortedEyeLens(const XrEyeView& view, int eye, int eye_w_px, int eye_h_px);

// A rotation between two OpenXR (HMD-axes) frames, expressed between the optical frames.
Eigen::Matrix3d opticalFromXr(const Eigen::Matrix3d& R_xr);

// The view a frame rendered without reprojection really shows: `eye` turned by the camera's
// error since capture. delta_R_opt is the reprojection rotation (ray_captured = delta_R *
// ray_desired, optical frame); the runtime, told this pose, reprojects to the real eye pose.
XrEyeView capturePoseView(const XrEyeView& eye, const Eigen::Matrix3d& delta_R_opt);

// Each eye's rotation for the distortion pass (optical frame): its own turn from the head
// (canted displays), then the reprojection delta_R_opt. With `capture_pose_layer` the eyes are
// drawn as captured and `layer_eyes` (else frame.eyes) say where those views point, so the
// runtime does the rotation.
std::array<Eigen::Matrix3d, 2> xrEyeRotations(const XrFrame& frame,
                                              const Eigen::Matrix3d& delta_R_opt,
                                              bool capture_pose_layer,
                                              std::array<XrEyeView, 2>& layer_eyes);

}  // namespace periscope::renderer
