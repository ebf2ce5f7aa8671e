// app/src/command_context.cpp — loading the configuration for a subcommand.
#include "app/src/command_context.h"

#include <spdlog/spdlog.h>

namespace periscope::app {

std::optional<LoadedConfig> CommandContext::loadConfig() {
  std::optional<std::filesystem::path> file;
  if (config_file) file = *config_file;
  auto loaded = loadAppConfig(file, overrides);
  if (!loaded) {
    spdlog::error("{}", loaded.error().message);
    exit_code = kExitUsage;
    return std::nullopt;
  }
  const std::string& level = log_level.empty() ? loaded->config.log.level : log_level;
  spdlog::set_level(spdlog::level::from_str(level));
  return std::move(*loaded);
}

}  // namespace periscope::app
