// renderer/src/lens_tuning.cpp — tuning steps and writing them back into the TOML file.
#include "renderer/lens_tuning.h"

#include <toml++/toml.h>

#include <algorithm>
#include <fstream>

#include "core/config.h"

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
  toml::table root;
  if (std::filesystem::exists(file)) {
    auto loaded = core::loadConfigFile(file);
    if (!loaded) return loaded.error();
    root = std::move(*loaded);
  }
  auto section = [&root](const char* name) -> toml::table* {
    if (!root.contains(name)) root.insert(name, toml::table{});
    return root[name].as_table();
  };
  toml::table* hmd = section("hmd");
  toml::table* rend = section("renderer");
  if (!hmd || !rend)
    return core::Error{"cannot save lens tuning to " + file.string() +
                       ": [hmd] or [renderer] is not a table"};
  hmd->insert_or_assign("lens_separation_m", t.lens_separation_m);
  hmd->insert_or_assign("warp_scale_m", t.warp_scale_m);
  rend->insert_or_assign("alignment_deg", toml::array{t.alignment_deg[0], t.alignment_deg[1]});
  std::ofstream out(file, std::ios::trunc);
  if (!out) return core::Error{"cannot write lens tuning to " + file.string()};
  out << toml::toml_formatter(root) << "\n";
  if (!out) return core::Error{"writing lens tuning to " + file.string() + " failed"};
  return {};
}

}  // namespace periscope::renderer
