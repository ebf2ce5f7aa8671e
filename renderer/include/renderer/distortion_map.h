// renderer/distortion_map.h — the whole display-pixel -> camera-pixel mapping, as pure C++.
//
// For each display pixel and colour channel: lensRay() (lens_model.h), then the eye's rotation
// (reprojection and alignment, composed with the camera's rectification), then
// core::projectRay() into that eye's half of the side-by-side camera frame, then a bilinear
// sample faded to black near the camera image's edge. renderReference() is the CPU reference
// (double precision) the GPU path is tested against; shaders/distortion_direct.frag mirrors
// mapDisplayPixel() line for line. docs/distortion.md states the formula.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/camera_model.h"
#include "core/result.h"
#include "core/stereo_frame.h"
#include "renderer/image.h"
#include "renderer/lens_model.h"

namespace periscope::renderer {

// What the caller may change per run (alignment) or per frame (reprojection).
struct ViewOptions {
  // Reprojection rotation per eye, in the eye frame: ray_view = delta_R * ray_eye. Identity
  // unless the run loop supplies the head motion since the frame's capture.
  std::array<Eigen::Matrix3d, 2> delta_R{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  // Per-eye horizontal alignment (stereo convergence), degrees; positive turns the view right.
  std::array<double, 2> alignment_deg{0, 0};
  double edge_fade_px = 8;  // ramp to black over this many camera pixels at the image edge
};

struct EyeMapping {
  EyeLens lens;
  core::CameraIntrinsics camera;
  int camera_x0_px = 0;                                     // this eye's half in the frame
  Eigen::Matrix3d R_cam_eye = Eigen::Matrix3d::Identity();  // ray_cam = R_cam_eye * ray_eye
};

struct DistortionSetup {
  int display_w_px = 0;
  int display_h_px = 0;
  int frame_w_px = 0;  // side-by-side camera frame the mapping reads
  int frame_h_px = 0;
  double edge_fade_px = 0;
  std::array<EyeMapping, 2> eyes;
};

// Yaw (about y, positive looks right), pitch (about x, positive looks up), roll (about z), in
// the eye frame (x right, y down, z forward): R = Ry(yaw) * Rx(pitch) * Rz(roll).
Eigen::Matrix3d viewRotationFromYawPitchRollDeg(double yaw_deg, double pitch_deg, double roll_deg);

// R_cam_eye = R_rect_cam^T * delta_R * Ry(alignment).
Eigen::Matrix3d composeEyeRotation(const core::EyeCamera& camera, const Eigen::Matrix3d& delta_R,
                                   double alignment_deg);

// Validates the profile and the calibration (both eyes the same size) and builds the mapping.
core::Result<DistortionSetup> makeDistortionSetup(const HmdProfile& profile,
                                                  const core::StereoCalibration& calibration,
                                                  const ViewOptions& view);
// Replaces the per-eye rotations (the reprojection path; no allocation).
void updateViewRotation(DistortionSetup& setup, const core::StereoCalibration& calibration,
                        const ViewOptions& view);

struct CameraSample {
  Eigen::Vector2d frame_px;  // in the whole side-by-side frame (OpenCV pixel centres)
  double weight = 0;         // edge fade in [0, 1]; the output is weight * bilinear sample
};

// Display pixel (whole screen, y down) and channel -> where to sample; nullopt -> black.
std::optional<CameraSample> mapDisplayPixel(const DistortionSetup& setup, const Eigen::Vector2d& px,
                                            int channel);

// CPU reference: renders `frame` (RGB8, BGR8, BGRA8, GRAY8 or YUYV) into `out` (RGB8, display
// size). Errors name the size or format that does not match the setup.
core::Status renderReference(const DistortionSetup& setup, const core::StereoFrame& frame,
                             RgbImage& out);

// The static part of the mapping (steps 1-2 of docs/distortion.md, the lens): for every display
// pixel (row 0 at the top), lensRay() of its eye with every aberration scale 1, as interleaved
// (x, y) tangents. Channel c's tangent is exactly aberration[c] times it, so one table serves all
// three channels; it changes only when the lens does (a re-tune), never per frame.
void buildLensTangentTable(const DistortionSetup& setup, std::vector<float>& tangent_xy);

// The static part on a grid instead of per pixel: a distortion mesh (the Oculus SDK's way) over
// one eye's viewport (the columns mapDisplayPixel() gives that eye), vertices every `cell_px`
// pixels and on the viewport's edges, each with lensRay() at that point with every aberration
// scale 1 (as buildLensTangentTable()). The GPU applies rotation and camera model per vertex and
// interpolates the camera pixel linearly inside each cell, so the mesh must be fine enough for the
// mapping's curvature; the tests hold it to the same 50 dB against renderReference().
struct LensMeshVertex {
  float viewport_x_px, viewport_y_px;  // window position in the eye's viewport, y UP (GL's)
  float tangent_x, tangent_y;
};
struct LensMesh {
  int viewport_x0_px = 0, viewport_w_px = 0, viewport_h_px = 0;
  std::vector<LensMeshVertex> vertices;
  std::vector<std::uint32_t> indices;  // triangles, two per cell
};
void buildLensMesh(const DistortionSetup& setup, int eye, int cell_px, LensMesh& mesh);

// The largest mesh cell, from max_cell_px halving down to 2, whose linear interpolation stays
// within tolerance_px camera pixels of the exact mapping (green channel, the setup's rotations)
// at every cell's centre and edge midpoints: a small display or a strongly bent lens gets a
// finer mesh. Returns 1 (one cell per pixel) if even 2 is too coarse.
int lensMeshCellPx(const DistortionSetup& setup, int max_cell_px, double tolerance_px);

// The same mapping as per-pixel float maps for cv::remap-style resamplers (one channel: G).
void buildRemapTables(const DistortionSetup& setup, int channel, std::vector<float>& map_x,
                      std::vector<float>& map_y);

}  // namespace periscope::renderer
