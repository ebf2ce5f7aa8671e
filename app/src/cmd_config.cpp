// app/src/cmd_config.cpp — `periscope config`: print the effective or the example configuration.
#include <iostream>

#include "app/src/commands.h"

namespace periscope::app {

void addConfigCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand("config", "Print the effective configuration or the example file");
  auto print = std::make_shared<bool>(false);
  auto example = std::make_shared<bool>(false);
  cmd->add_flag("--print", *print, "Effective configuration after the file and --set overrides");
  cmd->add_flag("--example", *example, "The documented example periscope.toml (all defaults)");
  cmd->callback([&ctx, print, example] {
    if (*example) {
      std::cout << exampleConfigToml();
      return;
    }
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    (void)*print;  // printing is the default action; the flag makes it explicit
    std::cout << toml::toml_formatter(loaded->effective) << "\n";
  });
}

}  // namespace periscope::app
