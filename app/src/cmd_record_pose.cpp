// app/src/cmd_record_pose.cpp — `periscope record-pose`: write head poses from any source to a log.
//
// The log is the Periscope pose CSV (tracking/pose_log.h; the same columns as head_pose.csv),
// which `pose.source = "log"` replays, written by tracking's loop (tracking/pose_recording.h):
// only fresh samples. Stops after --duration-s or on SIGINT/SIGTERM.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "app/src/commands.h"
#include "tracking/pose_recording.h"

namespace periscope::app {

void addRecordPoseCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "record-pose", "Record head poses from the [pose] source to a CSV log (replayable)");
  struct Options {
    std::string out = "-";
    double duration_s = 10.0;
    double poll_hz = 500.0;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("-o,--out", o->out, "Output file ('-' for stdout)")->capture_default_str();
  cmd->add_option("--duration-s", o->duration_s, "How long to record, seconds")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  cmd->add_option("--poll-hz", o->poll_hz, "How often the source is read, hertz")
      ->check(CLI::Range(1.0, 5000.0))
      ->capture_default_str();
  cmd->callback([&ctx, o] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    auto source = tracking::openPoseSource(loaded->config.pose);
    if (!source) {
      spdlog::error("{}", source.error().message);
      ctx.exit_code = 1;
      return;
    }
    std::ofstream file;
    if (o->out != "-") {
      file.open(o->out, std::ios::binary | std::ios::trunc);
      if (!file) {
        spdlog::error("record-pose: cannot create {}", o->out);
        ctx.exit_code = 1;
        return;
      }
    }
    std::ostream& out = o->out == "-" ? std::cout : file;
    spdlog::info("record-pose: {} for {} s at {} Hz to {}", (*source)->describe(), o->duration_s,
                 o->poll_hz, o->out);
    const std::int64_t written = tracking::recordPoseLog(**source, out, o->duration_s, o->poll_hz);
    if (!out) {
      spdlog::error("record-pose: writing {} failed", o->out);
      ctx.exit_code = 1;
      return;
    }
    spdlog::info("record-pose: wrote {} samples", written);
  });
}

}  // namespace periscope::app
