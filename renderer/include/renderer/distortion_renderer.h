// renderer/distortion_renderer.h — the GPU path: stream camera frames in, draw the single pass.
//
// The lens part of the mapping lives in a distortion mesh or a float texture rebuilt only by
// create() and setMapping(); draw() evaluates rotation and camera model (GpuRendererOptions).
//
// Threads: create, upload, draw and read back on the thread whose GL context is current (a
// HeadlessContext or the window). Frame upload goes through a ring of pixel buffer objects so
// the copy never waits for the GPU; nothing is allocated after create(). Inputs are RGB8,
// BGR8, BGRA8, GRAY8 (swizzled to RGB by the texture) or YUYV (one conversion pass at camera
// resolution first; the distortion pass still resamples the camera image once).
#pragma once

#include <filesystem>
#include <memory>

#include "core/result.h"
#include "core/stereo_frame.h"
#include "renderer/distortion_map.h"
#include "renderer/frame_timing.h"
#include "renderer/image.h"
#include "renderer/renderer_config.h"

namespace periscope::renderer {

struct GpuRendererOptions {
  std::filesystem::path shader_dir;  // empty: the shaders embedded in the binary
  int pbo_count = 3;                 // upload buffers in flight, 1..8
  // true: the lens part of the mapping is a float texture made when the lens changes, and each
  // frame evaluates only rotation + camera model (distortion.frag, one draw per eye). false: the
  // whole mapping per pixel and channel in one draw (distortion_direct.frag), kept to compare.
  bool lens_table = true;
  // With lens_table: > 0 puts the lens part on a distortion mesh with a vertex every this many
  // display pixels (buildLensMesh(); distortion_mesh.vert/.frag): rotation and camera model per
  // vertex, not per pixel. 0: the per-pixel lens table (distortion.frag).
  int mesh_cell_px = 16;
  // The mesh is refined (cells halved) until interpolating across a cell strays at most this
  // many camera pixels from the exact mapping (lensMeshCellPx()).
  double mesh_tolerance_px = 0.06;
};

// The GPU pass's options from [renderer] (every display target, and `periscope render`).
GpuRendererOptions gpuRendererOptions(const RendererConfig& renderer);

class DistortionRenderer {
 public:
  // Compiles the shaders and allocates textures, buffers and timer queries for frames of
  // `setup`'s size in `format`. Errors name the shader file and carry the driver's log.
  static core::Result<std::unique_ptr<DistortionRenderer>> create(
      const DistortionSetup& setup, core::PixelFormat format, const GpuRendererOptions& options);
  ~DistortionRenderer();
  DistortionRenderer(const DistortionRenderer&) = delete;
  DistortionRenderer& operator=(const DistortionRenderer&) = delete;

  // Streams a frame to the GPU. Errors (no GL call made) if its size or format is not the one
  // the renderer was created for.
  core::Status upload(const core::StereoFrame& frame);
  // New per-eye rotations (reprojection); takes effect at the next draw. No allocation.
  void setEyeRotations(const Eigen::Matrix3d& R_cam_eye_left,
                       const Eigen::Matrix3d& R_cam_eye_right);
  // A whole new mapping (lens re-tuned from the HUD, new calibration) of the same sizes.
  // Not for every frame: it looks uniforms up by name.
  core::Status setMapping(const DistortionSetup& setup);
  // Draws the display image into the bound draw framebuffer (viewport = display size).
  void draw();
  // Blocks until the GPU has executed everything submitted (offline rendering, benchmarks).
  void finish();
  // Collects finished timer queries into timing() without waiting (draw() does this too).
  void pollGpuTiming();
  // Timing of the last upload + draw; swap_ns and missed_vsync are filled by the window.
  FrameTiming& timing() { return timing_; }

  int displayWidthPx() const { return setup_.display_w_px; }
  int displayHeightPx() const { return setup_.display_h_px; }
  // The distortion mesh's cell in display pixels as refined for the current mapping; 0 without
  // a mesh.
  int meshCellPx() const;

 private:
  struct Gl;
  DistortionRenderer(const DistortionSetup& setup, core::PixelFormat format);
  core::Status uploadMappingUniforms();
  core::Status uploadLensTable();
  core::Status uploadLensMesh();
  DistortionSetup setup_;
  core::PixelFormat format_;
  std::unique_ptr<Gl> gl_;
  FrameTiming timing_;
  std::int64_t frame_index_ = 0;
  bool rotations_dirty_ = true;
};

// An RGBA8 framebuffer object of the display size, for offline rendering and tests.
class OffscreenTarget {
 public:
  static core::Result<std::unique_ptr<OffscreenTarget>> create(int width_px, int height_px);
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;

  void bind();  // as the draw and read framebuffer
  // Waits for the GPU and copies the image into `out` (row 0 at the top).
  void readBack(RgbImage& out);

 private:
  OffscreenTarget() = default;
  unsigned fbo_ = 0, color_ = 0;
  int width_px_ = 0, height_px_ = 0;
  std::vector<std::uint8_t> rows_;  // read-back staging, bottom row first
};

}  // namespace periscope::renderer
