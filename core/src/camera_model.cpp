// core/camera_model.cpp — OpenCV-compatible projection and its iterative inverse.
#include "core/camera_model.h"

#include <cmath>

namespace periscope::core {
namespace {

// Fisheye: theta -> theta_d and its derivative.
double fisheyeThetaD(const std::array<double, 8>& k, double theta, double* derivative) {
  const double t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
  if (derivative) {
    *derivative = 1 + 3 * k[0] * t2 + 5 * k[1] * t4 + 7 * k[2] * t6 + 9 * k[3] * t8;
  }
  return theta * (1 + k[0] * t2 + k[1] * t4 + k[2] * t6 + k[3] * t8);
}

// Radial-tangential on normalised coordinates.
Eigen::Vector2d radtanDistort(const std::array<double, 8>& d, const Eigen::Vector2d& p) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + d[0] * r2 + d[1] * r4 + d[4] * r6) / (1 + d[5] * r2 + d[6] * r4 + d[7] * r6);
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {xd, yd};
}

}  // namespace

std::optional<Eigen::Vector2d> projectRay(const CameraIntrinsics& cam, const Eigen::Vector3d& ray) {
  if (!(ray.z() > 0)) return std::nullopt;
  const Eigen::Vector2d n(ray.x() / ray.z(), ray.y() / ray.z());
  Eigen::Vector2d d = n;
  switch (cam.model) {
    case DistortionModel::kNone:
      break;
    case DistortionModel::kFisheye: {
      const double r = n.norm();
      if (r > 1e-12) {
        const double theta = std::atan(r);
        double slope = 0;
        const double theta_d = fisheyeThetaD(cam.distortion, theta, &slope);
        if (slope <= 0) return std::nullopt;  // past the polynomial's fold: not a real pixel
        d = n * (theta_d / r);
      }
      break;
    }
    case DistortionModel::kRadialTangential:
      d = radtanDistort(cam.distortion, n);
      break;
  }
  return Eigen::Vector2d(cam.fx_px * d.x() + cam.cx_px, cam.fy_px * d.y() + cam.cy_px);
}

std::optional<Eigen::Vector3d> unprojectPixel(const CameraIntrinsics& cam,
                                              const Eigen::Vector2d& px) {
  const Eigen::Vector2d d((px.x() - cam.cx_px) / cam.fx_px, (px.y() - cam.cy_px) / cam.fy_px);
  Eigen::Vector2d n = d;
  switch (cam.model) {
    case DistortionModel::kNone:
      break;
    case DistortionModel::kFisheye: {
      const double theta_d = d.norm();
      if (theta_d > 1e-12) {
        double theta = theta_d;  // Newton on theta_d(theta) = target
        bool converged = false;
        for (int i = 0; i < 50; ++i) {
          double slope = 0;
          const double f = fisheyeThetaD(cam.distortion, theta, &slope) - theta_d;
          if (slope <= 0) return std::nullopt;
          const double step = f / slope;
          theta -= step;
          if (std::abs(step) < 1e-14) {
            converged = true;
            break;
          }
        }
        if (!converged || theta <= 0 || theta >= 1.5707963) return std::nullopt;
        n = d * (std::tan(theta) / theta_d);
      }
      break;
    }
    case DistortionModel::kRadialTangential: {
      // Gauss-Newton with a numeric Jacobian: robust for strong distortion, unlike fixed point.
      bool converged = false;
      for (int i = 0; i < 100; ++i) {
        const Eigen::Vector2d err = radtanDistort(cam.distortion, n) - d;
        if (err.norm() < 1e-14) {
          converged = true;
          break;
        }
        Eigen::Matrix2d J;
        const double h = 1e-7;
        for (int c = 0; c < 2; ++c) {
          Eigen::Vector2d e = Eigen::Vector2d::Zero();
          e[c] = h;
          J.col(c) = (radtanDistort(cam.distortion, n + e) - radtanDistort(cam.distortion, n - e)) /
                     (2 * h);
        }
        n -= J.colPivHouseholderQr().solve(err);
        if (!n.allFinite()) return std::nullopt;
      }
      if (!converged) return std::nullopt;
      break;
    }
  }
  return Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
}

CameraIntrinsics scaledIntrinsics(CameraIntrinsics k, double scale) {
  k.fx_px *= scale;
  k.fy_px *= scale;
  k.cx_px = (k.cx_px + 0.5) * scale - 0.5;
  k.cy_px = (k.cy_px + 0.5) * scale - 0.5;
  k.width_px = static_cast<int>(std::lround(k.width_px * scale));
  k.height_px = static_cast<int>(std::lround(k.height_px * scale));
  return k;
}

StereoCalibration scaledCalibration(StereoCalibration c, double scale) {
  c.left.intrinsics = scaledIntrinsics(c.left.intrinsics, scale);
  c.right.intrinsics = scaledIntrinsics(c.right.intrinsics, scale);
  return c;
}

CameraIntrinsics approximateOvrvisionIntrinsics() {
  CameraIntrinsics c;
  c.width_px = 640;
  c.height_px = 480;
  c.fx_px = 400;
  c.fy_px = 400;
  c.cx_px = 319.5;
  c.cy_px = 239.5;
  c.model = DistortionModel::kFisheye;
  c.distortion = {0.05, -0.01, 0, 0, 0, 0, 0, 0};
  return c;
}

StereoCalibration approximateOvrvisionCalibration() {
  StereoCalibration s;
  s.left.intrinsics = approximateOvrvisionIntrinsics();
  s.right.intrinsics = approximateOvrvisionIntrinsics();
  s.right_from_left_mm = Eigen::Vector3d(-60, 0, 0);
  s.origin = "default Ovrvision model (approximate, not calibrated)";
  return s;
}

}  // namespace periscope::core
