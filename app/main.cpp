// app/main.cpp — the `periscope` command line: global options, then one subcommand.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "app/src/commands.h"
#include "app/version.h"
#include "core/stop_signal.h"

namespace periscope::app {

namespace {

// The first word that is not a global option or its value: the subcommand the user typed (or
// nothing). CLI11 alone would only say "A subcommand is required" for a mistyped one.
std::optional<std::string> typedSubcommand(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") return std::nullopt;
    if (!a.empty() && a[0] == '-') {
      const bool takes_value = a == "-c" || a == "--config" || a == "--set" || a == "--log-level";
      if (takes_value) ++i;
      continue;
    }
    return a;
  }
  return std::nullopt;
}

std::string subcommandList(const CLI::App& cli) {
  std::string names;
  for (const CLI::App* sub : cli.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

}  // namespace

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
  app::addRobotNodeCommand(cli, ctx);

  // Exit codes (docs/commands.md, "Exit codes"): 0 ok, 1 runtime failure, 2 invalid configuration or
  // usage, 3 a check that was asked for did not pass.
  if (auto typed = app::typedSubcommand(argc, argv)) {
    const auto subs = cli.get_subcommands([&](const CLI::App* s) { return s->check_name(*typed); });
    if (subs.empty()) {
      std::cerr << "periscope: unknown subcommand '" << *typed
                << "'; the subcommands are: " << app::subcommandList(cli)
                << " (see periscope --help)\n";
      return app::kExitUsage;
    }
  }
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (105 for a missing file, 109 for an unknown option, ...) all mean
    // "the command line is wrong".
    cli.exit(e);
    if (dynamic_cast<const CLI::RequiredError*>(&e) && !app::typedSubcommand(argc, argv))
      std::cerr << "The subcommands are: " << app::subcommandList(cli) << "\n";
    spdlog::shutdown();
    return app::kExitUsage;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    spdlog::shutdown();
    return app::kExitRuntimeFailure;
  }
  spdlog::shutdown();
  return ctx.exit_code;
}
