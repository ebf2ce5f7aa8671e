// renderer/src/renderer_config.cpp — binding the display, HMD and renderer sections.
#include "renderer/renderer_config.h"

namespace periscope::renderer {

void bindDisplayConfig(core::ConfigBinder& b, DisplayConfig& c) {
  b.choice("mode", c.mode, kDisplayModeNames,
           "Where `periscope run` draws: fullscreen on a monitor (the headset), a window, "
           "offscreen, or through the OpenXR runtime (docs/openxr.md)");
  b.value("monitor", c.monitor,
          "Fullscreen monitor: its name (as GLFW reports it) or index; empty = primary");
  b.value("window_width_px", c.window_width_px, {64, 16384}, "Window width, pixels (windowed)");
  b.value("window_height_px", c.window_height_px, {64, 16384}, "Window height, pixels (windowed)");
  b.value("vsync", c.vsync, "Wait for vertical sync on swap");
  b.value("refresh_hz", c.refresh_hz, {1.0, 1000.0},
          "Refresh rate for missed-vsync detection when the monitor does not report one, Hz");
  b.choice("openxr_space", c.openxr_space, kOpenXrSpaceNames,
           "OpenXR: the reference space head poses and layers are in (seated LOCAL, room STAGE)");
  b.choice("openxr_layer", c.openxr_layer, kOpenXrLayerNames,
           "OpenXR: reprojected = Periscope rotates each frame into the predicted eye views; "
           "capture_pose = the frame is submitted at the camera's capture-time view and the "
           "runtime reprojects");
  b.value("openxr_resolution_scale", c.openxr_resolution_scale, {0.1, 4.0},
          "OpenXR: eye image size as a fraction of the runtime's recommended size");
  b.choice("openxr_graphics", c.openxr_graphics, kOpenXrGraphicsNames,
           "OpenXR: the session's OpenGL context: egl = headless, no display server "
           "(XR_MNDX_egl_enable); glx = a window on X11 that mirrors the eyes "
           "(XR_KHR_opengl_enable)");
}

void bindHmdConfig(core::ConfigBinder& b, HmdConfig& c) {
  b.choice("profile", c.profile, kHmdProfileNames,
           "Headset lens profile: dk2 (Rift DK2), flat (desktop monitor, no lens), openhmd (read "
           "from the live OpenHMD device)");
  b.value("openhmd_device", c.openhmd_device, {0, 63}, "OpenHMD device index (profile openhmd)");
  b.value("lens_separation_m", c.lens_separation_m, {0.0, 0.5},
          "Override of the lens separation, metres; 0 = the profile's");
  b.value("warp_scale_m", c.warp_scale_m, {0.0, 0.5},
          "Override of the distortion warp scale (radius r = 1), metres; 0 = the profile's");
  b.value("eye_to_screen_m", c.eye_to_screen_m, {0.0, 1.0},
          "Override of the eye-to-screen distance (sets the field of view), metres; 0 = the "
          "profile's");
}

void bindRendererConfig(core::ConfigBinder& b, RendererConfig& c) {
  b.value("shader_dir", c.shader_dir,
          "Directory to read shaders from (edit without rebuilding); empty = the copy embedded "
          "in the binary");
  b.value("edge_fade_px", c.edge_fade_px, {0.0, 200.0},
          "Fade to black over this many camera pixels at the camera image's edge; 0 = hard edge");
  b.value("alignment_deg", c.alignment_deg, {-20.0, 20.0},
          "Per-eye horizontal alignment [left, right] for stereo convergence, degrees; positive "
          "turns that eye's view right");
  b.value("pbo_count", c.pbo_count, {1, 8}, "Pixel buffer objects in the frame upload ring");
  b.value("lens_table", c.lens_table,
          "Precompute the lens part of the mapping into a float texture (rebuilt on a re-tune); "
          "false = evaluate the whole mapping per pixel (the slower one-pass shader)");
  b.value("mesh_cell_px", c.mesh_cell_px, {0, 256},
          "With lens_table: the lens part on a distortion mesh with a vertex every this many "
          "display pixels (finer where the mapping bends more than 0.06 camera pixels across a "
          "cell), rotation and camera model per vertex; 0 = per pixel from a float texture");
}

core::Result<HmdProfile> resolveHmdProfile(const HmdConfig& c) {
  HmdProfile p;
  switch (c.profile) {
    case HmdProfileKind::kDk2:
      p = dk2Profile();
      break;
    case HmdProfileKind::kFlat:
      p = flatProfile();
      break;
    case HmdProfileKind::kOpenHmd: {
      auto live = openHmdProfile(c.openhmd_device);
      if (!live) return live.error();
      p = std::move(*live);
      break;
    }
  }
  if (c.lens_separation_m > 0) p.lens_separation_m = c.lens_separation_m;
  if (c.warp_scale_m > 0) p.warp_scale_m = c.warp_scale_m;
  if (c.eye_to_screen_m > 0) p.eye_to_screen_m = c.eye_to_screen_m;
  if (auto st = validateProfile(p); !st) return st.error();
  return p;
}

}  // namespace periscope::renderer
