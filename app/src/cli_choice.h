// app/src/cli_choice.h — a command-line option spelled like a config enum, from the same table.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "capture/capture_config.h"
#include "core/config.h"

namespace periscope::app {

// `--flag VALUE` where VALUE is one of `names` (the config key's own spellings): a bad value is
// rejected by CLI11 with the allowed list; a good one sets `out`. `names` and `out` must outlive
// the parse (the tables are constants; `out` lives in the command's flags).
template <class E, std::size_t N>
CLI::Option* addChoiceOption(CLI::App& cmd, const std::string& flag, std::optional<E>& out,
                             const core::EnumNames<E, N>& names, const std::string& help) {
  return cmd
      .add_option_function<std::string>(
          flag, [&out, &names](const std::string& s) { out = core::enumValue(names, s); }, help)
      ->check(CLI::IsMember(core::enumSpellings(names)));
}

// The table as a map for CLI11's CheckedTransformer, for an option of the enum type itself
// (a bad value is rejected with the allowed list).
template <class E, std::size_t N>
std::map<std::string, E> enumMap(const core::EnumNames<E, N>& names) {
  std::map<std::string, E> out;
  for (const auto& [n, e] : names) out.emplace(n, e);
  return out;
}

// The override `key=spelling` that sets a config enum to `v`.
template <class E, std::size_t N>
std::string enumOverride(const std::string& key, const core::EnumNames<E, N>& names, E v) {
  return key + "=" + std::string(core::enumName(names, v));
}

// `--camera NAME`: camera.source = NAME, one of its spellings; with_network false leaves out
// "network" (the robot node cannot re-stream the stream).
inline CLI::Option* addCameraOption(CLI::App& cmd, std::optional<capture::CameraSource>& source,
                                    const std::string& help, bool with_network = true) {
  std::vector<std::string> allowed;
  for (const auto& [n, e] : capture::kCameraSourceNames)
    if (with_network || e != capture::CameraSource::kNetwork) allowed.emplace_back(n);
  return cmd
      .add_option_function<std::string>(
          "--camera",
          [&source](const std::string& s) {
            source = core::enumValue(capture::kCameraSourceNames, s);
          },
          help)
      ->check(CLI::IsMember(allowed));
}

// The override `--camera` stands for.
inline void cameraOverrides(const std::optional<capture::CameraSource>& source,
                            std::vector<std::string>& overrides) {
  if (source)
    overrides.push_back(enumOverride("camera.source", capture::kCameraSourceNames, *source));
}

}  // namespace periscope::app
