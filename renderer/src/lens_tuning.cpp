// renderer/src/lens_tuning.cpp — tuning steps and writing them back into the TOML file in place.
#include "renderer/lens_tuning.h"

#include <algorithm>

#include "core/config_edit.h"

namespace periscope::renderer {
namespace {

constexpr double kLengthStepM = 0.0005;
constexpr double kAngleStepDeg = 0.1;

}  // namespace

LensTuning tuningFrom(const HmdProfile& profile, const RendererConfig& renderer) {
  LensTuning t;
  t.lens_separation_m = profile.lens_separation_m;
  t.warp_scale_m = eyeLens(profile, Eye::kLeft).warp_scale_m;
  t.alignment_deg = renderer.alignment_deg;
  return t;
}

void applyTuningKey(LensTuning& t, TuningKey key) {
  auto step = [](double& v, double d, double lo, double hi) { v = std::clamp(v + d, lo, hi); };
  switch (key) {
    case TuningKey::kSeparationDown:
      step(t.lens_separation_m, -kLengthStepM, 0.001, 0.5);
      break;
    case TuningKey::kSeparationUp:
      step(t.lens_separation_m, kLengthStepM, 0.001, 0.5);
      break;
    case TuningKey::kWarpDown:
      step(t.warp_scale_m, -kLengthStepM, 0.001, 0.5);
      break;
    case TuningKey::kWarpUp:
      step(t.warp_scale_m, kLengthStepM, 0.001, 0.5);
      break;
    case TuningKey::kLeftAlignDown:
      step(t.alignment_deg[0], -kAngleStepDeg, -20, 20);
      break;
    case TuningKey::kLeftAlignUp:
      step(t.alignment_deg[0], kAngleStepDeg, -20, 20);
      break;
    case TuningKey::kRightAlignDown:
      step(t.alignment_deg[1], -kAngleStepDeg, -20, 20);
      break;
    case TuningKey::kRightAlignUp:
      step(t.alignment_deg[1], kAngleStepDeg, -20, 20);
      break;
  }
}

HmdProfile tunedProfile(HmdProfile profile, const LensTuning& t) {
  if (t.lens_separation_m > 0) profile.lens_separation_m = t.lens_separation_m;
  if (t.warp_scale_m > 0) profile.warp_scale_m = t.warp_scale_m;
  return profile;
}

core::Status saveTuning(const std::filesystem::path& file, const LensTuning& t) {
  using core::tomlDouble;
  auto st = core::editTomlFile(file, {{"hmd", "lens_separation_m", tomlDouble(t.lens_separation_m)},
                                      {"hmd", "warp_scale_m", tomlDouble(t.warp_scale_m)},
                                      {"renderer", "alignment_deg",
                                       "[ " + tomlDouble(t.alignment_deg[0]) + ", " +
                                           tomlDouble(t.alignment_deg[1]) + " ]"}});
  if (!st) return core::Error{"cannot save lens tuning: " + st.error().message};
  return {};
}

}  // namespace periscope::renderer
