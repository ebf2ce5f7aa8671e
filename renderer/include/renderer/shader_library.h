// renderer/shader_library.h — finds shader text: a directory on disk, or the copy embedded at
// build.
//
// The embedded copy (generated from shaders/* by CMake) lets an installed `periscope` run
// without a source tree; a directory (renderer.shader_dir, or the installed
// share/periscope/shaders) lets shaders be edited without rebuilding. No GL here.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/result.h"

namespace periscope::renderer {

struct EmbeddedShader {
  std::string_view name;  // file name, e.g. "distortion.frag"
  std::string_view text;
};
extern const std::span<const EmbeddedShader> kEmbeddedShaders;

struct ShaderSource {
  std::string name;    // file name
  std::string origin;  // the file's path, or "embedded"
  std::string text;
};

// `directory` empty: the embedded copy. Otherwise `directory/name`; errors name the path.
core::Result<ShaderSource> loadShaderSource(std::string_view name,
                                            const std::filesystem::path& directory);

// The source tree's shaders/ folder (tests use it to prove files and embedded copy agree).
std::filesystem::path sourceShaderDirectory();

}  // namespace periscope::renderer
