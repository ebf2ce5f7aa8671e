// renderer/lens_tuning.h — live tuning of the lens fit (as OpenHMD's example offers), and saving
// it back into the configuration file. Pure: no GL, no window.
//
// Keys (the HUD maps them): [ ] lens separation -/+ 0.5 mm, - = warp scale -/+ 0.5 mm,
// , . left-eye alignment -/+ 0.1 deg, ; ' right-eye alignment -/+ 0.1 deg.
#pragma once

#include <array>
#include <filesystem>

#include "core/result.h"
#include "renderer/lens_model.h"
#include "renderer/renderer_config.h"

namespace periscope::renderer {

struct LensTuning {
  double lens_separation_m = 0;
  double warp_scale_m = 0;  // 0: the profile's default (computed from the lens centres)
  std::array<double, 2> alignment_deg{0, 0};
};

enum class TuningKey {
  kSeparationDown,
  kSeparationUp,
  kWarpDown,
  kWarpUp,
  kLeftAlignDown,
  kLeftAlignUp,
  kRightAlignDown,
  kRightAlignUp,
};

// Tuning as configured: the profile's values with the config's overrides.
LensTuning tuningFrom(const HmdProfile& profile, const RendererConfig& renderer);
// One key step, clamped to the config's ranges.
void applyTuningKey(LensTuning& t, TuningKey key);
// The profile with the tuning applied (what the renderer draws with).
HmdProfile tunedProfile(HmdProfile profile, const LensTuning& t);

// Writes the tuning into `file` as hmd.lens_separation_m, hmd.warp_scale_m and
// renderer.alignment_deg: only the values that changed are replaced, on their own lines; every
// comment, the order and all other keys stay as they were (core/config_edit.h), and the file is
// replaced atomically. Creates the file if it does not exist. Errors name the file.
core::Status saveTuning(const std::filesystem::path& file, const LensTuning& t);

}  // namespace periscope::renderer
