// app/src/command_context.h — what every subcommand shares: the global options, the exit codes
// and the one way to load the configuration. Its own file so that no subcommand calls back into
// main.cpp, which only parses the command line and dispatches.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "app/src/app_config.h"

namespace periscope::app {

// Process exit codes, one table for every subcommand (docs/commands.md, "Exit codes").
constexpr int kExitOk = 0;
constexpr int kExitRuntimeFailure = 1;  // a device, file, network or run failed
constexpr int kExitUsage = 2;           // invalid configuration or command line
constexpr int kExitCheckFailed = 3;     // a check that was asked for did not pass

// Options every subcommand shares; filled by CLI11 before any subcommand callback runs.
struct CommandContext {
  std::optional<std::string> config_file;
  std::vector<std::string> overrides;  // --set key=value, in order
  std::string log_level;               // empty: the config's log.level
  int exit_code = 0;                   // set by the subcommand that ran

  // Loads and validates the configuration, applies the log level, and reports errors on
  // stderr; returns nullopt (and sets exit_code = 2) if the configuration is invalid.
  std::optional<LoadedConfig> loadConfig();
};

}  // namespace periscope::app
