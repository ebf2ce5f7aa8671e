// simcell/include/simcell/gl_virtual_camera.h — the simulated cell's stereo camera drawn by OpenGL: the same
// per-pixel rays, scene and shading as VirtualCamera (the CPU reference it is tested against),
// as a fragment shader (shaders/sim_cell.frag), read back into a BGR8 StereoFrame.
//
// Thread: create, render and destroy on the thread whose GL context is current (the virtual
// camera's capture thread, with its own HeadlessContext). The per-pixel rays and the sign glyphs
// are textures made once; render() sets two uniforms per eye, draws and reads back: no allocation
// after the first frame.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <string>

#include "simcell/scene.h"
#include "core/camera_model.h"
#include "core/result.h"
#include "core/stereo_frame.h"

namespace periscope::simcell {

class GlVirtualCamera {
 public:
  // Compiles the shader with `scene` written in and uploads the rays. `shader_dir` empty: the
  // shaders embedded in the binary. Errors name the shader and carry the driver's log.
  static core::Result<std::unique_ptr<GlVirtualCamera>> create(
      const core::StereoCalibration& calibration, const Scene& scene,
      const std::filesystem::path& shader_dir = {});
  ~GlVirtualCamera();
  GlVirtualCamera(const GlVirtualCamera&) = delete;
  GlVirtualCamera& operator=(const GlVirtualCamera&) = delete;

  // As VirtualCamera::render: T_base_cam is the rig's optical centre in the base frame (OpenCV
  // optical axes, mm); writes BGR8, left eye in the left half. Waits for the GPU (read back).
  void render(const Eigen::Isometry3d& T_base_cam, core::StereoFrame& out);

  int eyeWidthPx() const { return width_px_; }
  int heightPx() const { return height_px_; }

 private:
  struct Gl;
  GlVirtualCamera() = default;
  std::unique_ptr<Gl> gl_;
  int width_px_ = 0, height_px_ = 0;
  double baseline_mm_ = 0;
  Eigen::Matrix3d R_cam_eye_[2];
};

// The scene as GLSL constants (N_SPHERES, SPHERE[], ..., FLOOR_TILE_MM): what create() writes
// into shaders/sim_cell.frag. Fills `glyph_mask` (width 6 x the longest sign's characters, 7 rows
// per sign, 255 = ink) for the u_glyphs texture.
std::string sceneGlsl(const Scene& scene, std::vector<std::uint8_t>& glyph_mask,
                      int& glyph_mask_w_px);

}  // namespace periscope::simcell
