// app/src/commands.h — the `periscope` subcommands; each cmd_*.cpp adds one to the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

#include "app/src/command_context.h"

namespace periscope::app {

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
void addRunsCommand(CLI::App& app, CommandContext& ctx);

}  // namespace periscope::app
