// renderer/renderer_config.h — the [display], [hmd] and [renderer] configuration sections.
//
// After binding, values are in range; resolveHmdProfile() turns [hmd] into a checked profile
// (built-in, or read from a live OpenHMD device) with the config's overrides applied.
#pragma once

#include <array>
#include <string>

#include "core/config.h"
#include "core/result.h"
#include "renderer/lens_model.h"

namespace periscope::renderer {

// Where `periscope run` draws (display.mode).
enum class DisplayMode { kFullscreen, kWindowed, kHeadless, kOpenXr };
inline constexpr core::EnumNames<DisplayMode, 4> kDisplayModeNames{
    {{"fullscreen", DisplayMode::kFullscreen},
     {"windowed", DisplayMode::kWindowed},
     {"headless", DisplayMode::kHeadless},
     {"openxr", DisplayMode::kOpenXr}}};
// The OpenXR reference space: seated LOCAL or room-scale STAGE.
enum class OpenXrSpace { kLocal, kStage };
inline constexpr core::EnumNames<OpenXrSpace, 2> kOpenXrSpaceNames{
    {{"local", OpenXrSpace::kLocal}, {"stage", OpenXrSpace::kStage}}};
// Which view an OpenXR frame is submitted at: Periscope's reprojection, or the capture pose
// (the runtime reprojects).
enum class OpenXrLayer { kReprojected, kCapturePose };
inline constexpr core::EnumNames<OpenXrLayer, 2> kOpenXrLayerNames{
    {{"reprojected", OpenXrLayer::kReprojected}, {"capture_pose", OpenXrLayer::kCapturePose}}};
// The OpenXR session's OpenGL context: EGL (headless) or GLX (a mirror window on X11).
enum class OpenXrGraphics { kEgl, kGlx };
inline constexpr core::EnumNames<OpenXrGraphics, 2> kOpenXrGraphicsNames{
    {{"egl", OpenXrGraphics::kEgl}, {"glx", OpenXrGraphics::kGlx}}};
// Which lens profile [hmd] starts from.
enum class HmdProfileKind { kDk2, kFlat, kOpenHmd };
inline constexpr core::EnumNames<HmdProfileKind, 3> kHmdProfileNames{
    {{"dk2", HmdProfileKind::kDk2},
     {"flat", HmdProfileKind::kFlat},
     {"openhmd", HmdProfileKind::kOpenHmd}}};

struct DisplayConfig {
  DisplayMode mode = DisplayMode::kFullscreen;
  std::string monitor;              // fullscreen: monitor name or index; empty = primary
  int window_width_px = 1920;       // windowed size (fullscreen uses the monitor's mode)
  int window_height_px = 1080;
  bool vsync = true;
  double refresh_hz = 75;              // for missed-vsync detection when the monitor does not say
  OpenXrSpace openxr_space = OpenXrSpace::kLocal;
  OpenXrLayer openxr_layer = OpenXrLayer::kReprojected;
  double openxr_resolution_scale = 1.0;  // of the runtime's recommended eye size
  OpenXrGraphics openxr_graphics = OpenXrGraphics::kEgl;
};

struct HmdConfig {
  HmdProfileKind profile = HmdProfileKind::kDk2;
  int openhmd_device = 0;  // index in OpenHMD's device list
  // Overrides of the profile (0 = keep the profile's value); live tuning saves these.
  double lens_separation_m = 0;
  double warp_scale_m = 0;
  double eye_to_screen_m = 0;
};

struct RendererConfig {
  std::string shader_dir;  // empty: the shaders embedded in the binary
  double edge_fade_px = 8;
  std::array<double, 2> alignment_deg{0, 0};  // left, right; positive turns the view right
  int pbo_count = 3;
  bool lens_table = true;  // lens part of the mapping precomputed (GpuRendererOptions)
  int mesh_cell_px =
      16;  // with lens_table: distortion mesh cell (GpuRendererOptions); 0 = per pixel
};

void bindDisplayConfig(core::ConfigBinder& b, DisplayConfig& c);
void bindHmdConfig(core::ConfigBinder& b, HmdConfig& c);
void bindRendererConfig(core::ConfigBinder& b, RendererConfig& c);

// The profile [hmd] names, with its overrides, validated.
core::Result<HmdProfile> resolveHmdProfile(const HmdConfig& c);

// Every property of OpenHMD device `index` (screen, lenses, universal distortion and
// aberration). The eye-to-screen distance is derived from OpenHMD's vertical field of view.
core::Result<HmdProfile> openHmdProfile(int index);

}  // namespace periscope::renderer
