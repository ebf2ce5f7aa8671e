// app/src/commands.h — the `periscope` subcommands; each file adds one to the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/src/app_config.h"

namespace periscope::app {

// Process exit codes, one table for every subcommand (README, "Exit codes").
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

void addConfigCommand(CLI::App& app, CommandContext& ctx);
void addRunCommand(CLI::App& app, CommandContext& ctx);
void addRecordPoseCommand(CLI::App& app, CommandContext& ctx);
void addAnalyzeCommand(CLI::App& app, CommandContext& ctx);
void addRecordCommand(CLI::App& app, CommandContext& ctx);
void addCalibrateCommand(CLI::App& app, CommandContext& ctx);
void addRenderCommand(CLI::App& app, CommandContext& ctx);
void addAudioCommand(CLI::App& app, CommandContext& ctx);
void addSimRobotCommand(CLI::App& app, CommandContext& ctx);
void addExperimentCommand(CLI::App& app, CommandContext& ctx);
void addEstopCommand(CLI::App& app, CommandContext& ctx);
void addPredictCommand(CLI::App& app, CommandContext& ctx);
void addRobotNodeCommand(CLI::App& app, CommandContext& ctx);
void addExportCommand(CLI::App& app, CommandContext& ctx);
void addTelemetryCommand(CLI::App& app, CommandContext& ctx);

}  // namespace periscope::app
