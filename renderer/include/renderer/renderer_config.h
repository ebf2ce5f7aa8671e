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

struct DisplayConfig {
  std::string mode = "fullscreen";  // fullscreen | windowed | headless | openxr
  std::string monitor;              // fullscreen: monitor name or index; empty = primary
  int window_width_px = 1920;       // windowed size (fullscreen uses the monitor's mode)
  int window_height_px = 1080;
  bool vsync = true;
  double refresh_hz = 75;              // for missed-vsync detection when the monitor does not say
  std::string openxr_space = "local";  // local | stage
  std::string openxr_layer = "reprojected";  // reprojected | capture_pose
  double openxr_resolution_scale = 1.0;      // of the runtime's recommended eye size
  std::string openxr_graphics = "egl";       // egl (headless) | glx (a mirror window on X11)
};

struct HmdConfig {
  std::string profile = "dk2";  // dk2 | flat | openhmd
  int openhmd_device = 0;       // index in OpenHMD's device list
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
