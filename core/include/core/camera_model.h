// core/camera_model.h — pinhole camera with OpenCV-compatible lens distortion, as pure math.
//
// Shared by the renderer (display pixel -> camera pixel), capture (stereo calibration and its
// test images) and the simulated cell's virtual camera. The renderer's shader mirrors
// projectRay() line for line.
//
// Frames: OpenCV's camera frame, x right, y down, z forward (optical axis). A pixel's centre is at
// integer coordinates (OpenCV convention: (0,0) is the centre of the top-left pixel).
// Distortion models, matching OpenCV exactly:
// - kFisheye (cv::fisheye, Kannala-Brandt): theta = atan(r), theta_d = theta (1 + k1 theta^2 +
//   k2 theta^4 + k3 theta^6 + k4 theta^8), distorted point = (theta_d / r) (x, y).
// - kRadialTangential (cv::projectPoints, rational model): coefficients ordered
//   k1, k2, p1, p2, k3, k4, k5, k6.
// - kNone: ideal pinhole.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

#include "core/enum_names.h"

namespace periscope::core {

enum class DistortionModel { kNone, kFisheye, kRadialTangential };
// As calibration files write them.
inline constexpr EnumNames<DistortionModel, 3> kDistortionModelNames{
    {{"none", DistortionModel::kNone},
     {"fisheye", DistortionModel::kFisheye},
     {"radial_tangential", DistortionModel::kRadialTangential}}};

struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 400, fy_px = 400;
  double cx_px = 319.5, cy_px = 239.5;
  DistortionModel model = DistortionModel::kFisheye;
  // kFisheye: k1..k4 in [0..3]; kRadialTangential: k1, k2, p1, p2, k3, k4, k5, k6.
  std::array<double, 8> distortion{};
};

// One eye of a stereo camera: its lens plus the rectification rotation that turns rays in the
// raw camera frame into the common rectified frame (OpenCV stereoRectify's R1/R2):
// ray_rect = R_rect_cam * ray_cam.
struct EyeCamera {
  CameraIntrinsics intrinsics;
  Eigen::Matrix3d R_rect_cam = Eigen::Matrix3d::Identity();
};

struct StereoCalibration {
  EyeCamera left;
  EyeCamera right;
  Eigen::Vector3d right_from_left_mm = Eigen::Vector3d(-30, 0, 0);  // OpenCV's T, millimetres
  double rms_px = -1;  // reprojection RMS of the calibration; -1 when not calibrated
  double left_rms_px = -1, right_rms_px = -1;  // each eye's own calibration RMS; -1 unknown
  std::string origin;                          // "default (approximate)", a file path, ...
};

// Ray in the camera frame (need not be unit) -> distorted pixel. nullopt if the ray does not
// point forward (z <= 0), or (fisheye) leaves the range where the polynomial is monotonic.
std::optional<Eigen::Vector2d> projectRay(const CameraIntrinsics& cam, const Eigen::Vector3d& ray);

// Distorted pixel -> unit ray in the camera frame (iterative inverse of projectRay; accurate to
// better than 1e-9 rad inside the image). nullopt if the iteration does not converge.
std::optional<Eigen::Vector3d> unprojectPixel(const CameraIntrinsics& cam,
                                              const Eigen::Vector2d& px);

// The same lens imaged at `scale` times the resolution (pixel centres at integers, so the
// principal point scales about the image corner at (-0.5, -0.5)). Distortion is unchanged.
CameraIntrinsics scaledIntrinsics(CameraIntrinsics cam, double scale);
StereoCalibration scaledCalibration(StereoCalibration calibration, double scale);

// Approximate Ovrvision (original) model, 640x480 per eye, fisheye, about 92 degrees horizontal
// field of view. Not a calibration: good enough to see a plausible picture until a calibration
// file is given.
CameraIntrinsics approximateOvrvisionIntrinsics();
StereoCalibration approximateOvrvisionCalibration();

}  // namespace periscope::core
