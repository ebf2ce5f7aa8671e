// renderer/openhmd/openhmd_profile.cpp — an HMD profile read from a live OpenHMD device.
#include <openhmd/openhmd.h>

#include <cmath>
#include <memory>
#include <string>

#include "renderer/renderer_config.h"

namespace periscope::renderer {

core::Result<HmdProfile> openHmdProfile(int index) {
  std::unique_ptr<ohmd_context, decltype(&ohmd_ctx_destroy)> ctx(ohmd_ctx_create(),
                                                                 &ohmd_ctx_destroy);
  if (!ctx) return core::Error{"OpenHMD: could not create a context"};
  const int count = ohmd_ctx_probe(ctx.get());
  if (index < 0 || index >= count)
    return core::Error{"OpenHMD: device " + std::to_string(index) + " requested, " +
                       std::to_string(count) + " found"};
  const char* product = ohmd_list_gets(ctx.get(), index, OHMD_PRODUCT);
  const std::string name = std::string("openhmd:") + (product ? product : "?");
  ohmd_device* dev = ohmd_list_open_device(ctx.get(), index);
  if (!dev)
    return core::Error{"OpenHMD: cannot open device " + std::to_string(index) + " (" + name +
                       "): " + ohmd_ctx_get_error(ctx.get())};
  HmdProfile p;
  p.name = name;
  float f[4] = {};
  auto getf = [&](ohmd_float_value what) { return ohmd_device_getf(dev, what, f) == OHMD_S_OK; };
  int res = 0;
  bool ok = ohmd_device_geti(dev, OHMD_SCREEN_HORIZONTAL_RESOLUTION, &res) == OHMD_S_OK;
  p.h_resolution_px = res;
  ok = ok && ohmd_device_geti(dev, OHMD_SCREEN_VERTICAL_RESOLUTION, &res) == OHMD_S_OK;
  p.v_resolution_px = res;
  ok = ok && getf(OHMD_SCREEN_HORIZONTAL_SIZE);
  p.h_screen_size_m = f[0];
  ok = ok && getf(OHMD_SCREEN_VERTICAL_SIZE);
  p.v_screen_size_m = f[0];
  ok = ok && getf(OHMD_LENS_HORIZONTAL_SEPARATION);
  p.lens_separation_m = f[0];
  ok = ok && getf(OHMD_LENS_VERTICAL_POSITION);
  p.lens_vpos_m = f[0];
  ok = ok && getf(OHMD_LEFT_EYE_FOV);
  const double fov_rad = f[0];
  ok = ok && getf(OHMD_UNIVERSAL_DISTORTION_K);
  p.distortion_k = {f[0], f[1], f[2], f[3]};
  ok = ok && getf(OHMD_UNIVERSAL_ABERRATION_K);
  p.aberration = {f[0], f[1], f[2]};
  if (!ok) return core::Error{"OpenHMD: device " + name + " does not report its display geometry"};
  // OpenHMD's projection uses the FOV as the vertical field of the undistorted view.
  if (fov_rad > 0) p.eye_to_screen_m = (p.v_screen_size_m / 2) / std::tan(fov_rad / 2);
  if (auto st = validateProfile(p); !st) return st.error();
  return p;
}

}  // namespace periscope::renderer
