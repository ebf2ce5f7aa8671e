// renderer/src/shader_library.cpp — shader text from a directory or from the embedded copy.
#include "renderer/shader_library.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace periscope::renderer {

core::Result<ShaderSource> loadShaderSource(std::string_view name,
                                            const std::filesystem::path& directory) {
  if (directory.empty()) {
    for (const auto& s : kEmbeddedShaders)
      if (s.name == name) return ShaderSource{std::string(name), "embedded", std::string(s.text)};
    return core::Error{"no embedded shader named '" + std::string(name) + "'"};
  }
  const auto path = directory / std::string(name);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return core::Error{"cannot read shader file " + path.string() + ": " + std::strerror(errno)};
  std::ostringstream text;
  text << in.rdbuf();
  return ShaderSource{std::string(name), path.string(), text.str()};
}

std::filesystem::path sourceShaderDirectory() {
  return PERISCOPE_SOURCE_SHADER_DIR;
}

}  // namespace periscope::renderer
