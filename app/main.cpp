// app/main.cpp — the `periscope` command line: global options, then one subcommand.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "app/commands.h"
#include "app/version.h"
#include "core/stop_signal.h"

namespace periscope::app {

std::optional<LoadedConfig> CommandContext::loadConfig() {
  std::optional<std::filesystem::path> file;
  if (config_file) file = *config_file;
  auto loaded = loadAppConfig(file, overrides);
  if (!loaded) {
    spdlog::error("{}", loaded.error().message);
    exit_code = 2;
    return std::nullopt;
  }
  const std::string& level = log_level.empty() ? loaded->config.log.level : log_level;
  spdlog::set_level(spdlog::level::from_str(level));
  return std::move(*loaded);
}

}  // namespace periscope::app

int main(int argc, char** argv) {
  using namespace periscope;
  // Logs go to stderr so subcommands can print data (CSV, TOML) on stdout.
  spdlog::set_default_logger(spdlog::stderr_color_mt("periscope"));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  core::installStopSignalHandlers();

  app::CommandContext ctx;
  CLI::App cli{"Periscope: head-driven robot camera telepresence, one motion-to-photon loop"};
  cli.set_version_flag("--version", std::string("periscope ") + PERISCOPE_VERSION);
  cli.require_subcommand(1);
  cli.fallthrough();
  cli.add_option("-c,--config", ctx.config_file, "TOML configuration file (see periscope.toml)")
      ->check(CLI::ExistingFile);
  cli.add_option("--set", ctx.overrides, "Override one key: --set section.key=value (repeatable)");
  cli.add_option("--log-level", ctx.log_level, "Log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  cli.parse_complete_callback([&ctx] {
    if (!ctx.log_level.empty()) spdlog::set_level(spdlog::level::from_str(ctx.log_level));
  });

  app::addRunCommand(cli, ctx);
  app::addConfigCommand(cli, ctx);
  app::addRecordPoseCommand(cli, ctx);
  app::addAnalyzeCommand(cli, ctx);
  app::addRecordCommand(cli, ctx);
  app::addCalibrateCommand(cli, ctx);
  app::addRenderCommand(cli, ctx);
  app::addAudioCommand(cli, ctx);
  app::addSimRobotCommand(cli, ctx);
  app::addExperimentCommand(cli, ctx);
  app::addEstopCommand(cli, ctx);
  app::addPredictCommand(cli, ctx);

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    spdlog::shutdown();
    return 1;
  }
  spdlog::shutdown();
  return ctx.exit_code;
}
