// renderer/lens_model.h — the headset's lens as pure math: OpenHMD "universal" distortion.
//
// A profile describes the physical display (resolution, size in metres, lens positions) and the
// lens (four PanoTools coefficients, per-channel chromatic aberration scale). eyeLens() turns it
// into one eye's geometry, and lensRay() maps a display pixel of that eye to a viewing ray.
// docs/distortion.md gives the formula; shaders/distortion_direct.frag mirrors lensRay() line for
// line, and buildLensTangentTable() (distortion_map.h) tabulates it for shaders/distortion.frag.
//
// Coordinates: display pixels of one eye's viewport, x right, y DOWN (row 0 at the top), pixel
// centres at integer coordinates. Metres on the screen likewise, x right, y down, from the
// viewport's top-left corner. Rays are in the eye frame: x right, y down, z forward (the same
// axes as OpenCV's camera frame), expressed as tangents (x/z, y/z) with z = 1.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "core/result.h"

namespace periscope::renderer {

enum class Eye { kLeft = 0, kRight = 1 };

struct HmdProfile {
  std::string name;
  int h_resolution_px = 1920;  // whole screen, both eyes side by side
  int v_resolution_px = 1080;
  double h_screen_size_m = 0.12576;
  double v_screen_size_m = 0.07074;
  double lens_separation_m = 0.0635;  // distance between the two lens centres
  double lens_vpos_m = 0.03537;       // lens centre height, measured UP from the screen bottom
  double eye_to_screen_m = 0.041;     // turns metres on the screen into tangent angles
  // OpenHMD's HmdWarpParam (a, b, c, d): source radius = r (d + c r + b r^2 + a r^3).
  std::array<double, 4> distortion_k{0.247, -0.145, 0.103, 0.795};
  std::array<double, 3> aberration{0.985, 1.000, 1.015};  // R, G, B radius scale
  double warp_scale_m = 0;  // radius that the polynomial calls 1; 0 = OpenHMD's default
};

// Oculus Rift DK2 with OpenHMD's hand-calibrated universal distortion. The eye-to-screen
// distance (0.041 m, the DK1/HD value) is not in OpenHMD's profile: it sets the field of view.
HmdProfile dk2Profile();
// No lens: each half of a desktop monitor shows a pinhole view, 70 degrees vertical field.
HmdProfile flatProfile();
// The same physical screen drawn at another resolution (tests render small images).
HmdProfile withResolution(HmdProfile p, int h_resolution_px, int v_resolution_px);
// Checks sizes and coefficients are physical; errors name the field and the profile.
core::Status validateProfile(const HmdProfile& p);

// One eye's geometry, derived once from a profile.
struct EyeLens {
  int viewport_x0_px = 0;  // left edge of this eye's viewport on the whole screen
  int viewport_w_px = 960;
  int viewport_h_px = 1080;
  Eigen::Vector2d viewport_m{0.06288, 0.07074};  // viewport size in metres
  Eigen::Vector2d center_m{0.0, 0.0};            // lens centre in viewport metres (y down)
  double warp_scale_m = 0.03175;
  double eye_to_screen_m = 0.041;
  std::array<double, 4> k{0, 0, 0, 1};
  std::array<double, 3> aberration{1, 1, 1};
};

EyeLens eyeLens(const HmdProfile& p, Eye eye);

// The lens-centre position in this eye's viewport pixels (centres at integers).
Eigen::Vector2d lensCenterPx(const EyeLens& lens);

// Display pixel of one eye (viewport pixels) -> ray tangents for colour `channel` (0 R, 1 G, 2 B).
Eigen::Vector2d lensRay(const EyeLens& lens, const Eigen::Vector2d& pixel, int channel);

}  // namespace periscope::renderer
