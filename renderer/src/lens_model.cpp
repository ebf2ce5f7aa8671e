// renderer/lens_model.cpp — HMD profiles and the universal-distortion lens mapping.
#include "renderer/lens_model.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace periscope::renderer {

HmdProfile dk2Profile() {
  HmdProfile p;  // the defaults are the DK2
  p.name = "dk2";
  return p;
}

HmdProfile flatProfile() {
  HmdProfile p;
  p.name = "flat";
  p.h_screen_size_m = 0.5;
  p.v_screen_size_m = 0.28125;
  p.lens_separation_m = p.h_screen_size_m / 2;  // each eye centred in its half
  p.lens_vpos_m = p.v_screen_size_m / 2;
  // 70 degrees vertical field: half the height over tan(35 deg).
  p.eye_to_screen_m = (p.v_screen_size_m / 2) / std::tan(35.0 * M_PI / 180.0);
  p.distortion_k = {0, 0, 0, 1};
  p.aberration = {1, 1, 1};
  return p;
}

HmdProfile withResolution(HmdProfile p, int h_resolution_px, int v_resolution_px) {
  p.h_resolution_px = h_resolution_px;
  p.v_resolution_px = v_resolution_px;
  return p;
}

core::Status validateProfile(const HmdProfile& p) {
  auto bad = [&p](const std::string& what) {
    return core::Error{"HMD profile '" + p.name + "': " + what};
  };
  if (p.h_resolution_px < 2 || p.h_resolution_px % 2 != 0 || p.v_resolution_px < 1)
    return bad("resolution " + std::to_string(p.h_resolution_px) + "x" +
               std::to_string(p.v_resolution_px) + " must be positive with an even width");
  if (!(p.h_screen_size_m > 0) || !(p.v_screen_size_m > 0))
    return bad("screen size must be positive metres");
  if (!(p.lens_separation_m > 0) || p.lens_separation_m >= p.h_screen_size_m)
    return bad("lens separation must be in (0, screen width)");
  if (!(p.eye_to_screen_m > 0)) return bad("eye-to-screen distance must be positive");
  if (!(p.warp_scale_m >= 0)) return bad("warp scale must be >= 0 (0 = default)");
  for (double a : p.aberration)
    if (!(a > 0)) return bad("chromatic aberration scales must be positive");
  for (double k : p.distortion_k)
    if (!std::isfinite(k)) return bad("distortion coefficients must be finite");
  return {};
}

EyeLens eyeLens(const HmdProfile& p, Eye eye) {
  EyeLens l;
  l.viewport_w_px = p.h_resolution_px / 2;
  l.viewport_h_px = p.v_resolution_px;
  l.viewport_x0_px = eye == Eye::kLeft ? 0 : l.viewport_w_px;
  l.viewport_m = {p.h_screen_size_m / 2, p.v_screen_size_m};
  // Lens centres sit lens_separation apart about the screen's middle (OpenHMD's example).
  const double left_center_x = l.viewport_m.x() - p.lens_separation_m / 2;
  const double right_center_x = p.lens_separation_m / 2;
  const double center_y = p.v_screen_size_m - p.lens_vpos_m;  // y down
  l.center_m = {eye == Eye::kLeft ? left_center_x : right_center_x, center_y};
  // OpenHMD: r = 1 is the larger horizontal distance from a lens centre to the screen middle.
  l.warp_scale_m = p.warp_scale_m > 0 ? p.warp_scale_m : std::max(left_center_x, right_center_x);
  l.eye_to_screen_m = p.eye_to_screen_m;
  l.k = p.distortion_k;
  l.aberration = p.aberration;
  return l;
}

Eigen::Vector2d lensCenterPx(const EyeLens& lens) {
  return {lens.center_m.x() / lens.viewport_m.x() * lens.viewport_w_px - 0.5,
          lens.center_m.y() / lens.viewport_m.y() * lens.viewport_h_px - 0.5};
}

Eigen::Vector2d lensRay(const EyeLens& lens, const Eigen::Vector2d& pixel, int channel) {
  // Pixel centre -> metres in the viewport -> lens-centred, in units of the warp scale.
  const Eigen::Vector2d screen_m((pixel.x() + 0.5) / lens.viewport_w_px * lens.viewport_m.x(),
                                 (pixel.y() + 0.5) / lens.viewport_h_px * lens.viewport_m.y());
  const Eigen::Vector2d r = (screen_m - lens.center_m) / lens.warp_scale_m;
  const double r_mag = r.norm();
  const double scale =
      lens.k[3] + lens.k[2] * r_mag + lens.k[1] * r_mag * r_mag + lens.k[0] * r_mag * r_mag * r_mag;
  // Back to metres from the lens centre, scaled per colour channel for the lens's dispersion.
  const Eigen::Vector2d displaced_m = r * scale * lens.warp_scale_m * lens.aberration[channel];
  return displaced_m / lens.eye_to_screen_m;
}

}  // namespace periscope::renderer
