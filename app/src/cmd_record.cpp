// app/src/cmd_record.cpp — `periscope record`: the configured camera source (or a recording, with
// --input) to a lossless file (FFV1/Matroska or PNG sequence) plus a timestamps CSV, until
// Ctrl-C, a limit, the source's end, or a failure that is reported with what was kept. The loop
// is capture's (capture/record_session.h); this file opens the source and the recorder and reports.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "app/src/camera_registry.h"
#include "app/src/commands.h"
#include "capture/file_source.h"
#include "capture/record_session.h"

namespace periscope::app {

namespace {

// Exit codes (docs/recording.md).
constexpr int kExitWriteFailed = 1;   // the output could not be created or written
constexpr int kExitBadSource = 2;     // camera.source names no source that can be built here
constexpr int kExitNoFrames = 3;      // stopped (Ctrl-C, limit) before any frame arrived
constexpr int kExitSourceFailed = 4;  // the source failed, or stayed without signal too long

struct RecordOptions {
  std::string output;
  std::string input;            // a recording to copy; empty: the [camera] source
  std::int64_t max_frames = 0;  // 0: no limit
  double duration_s = 0;        // 0: no limit
  double no_signal_timeout_s = 10;
};

// A recording played once, every frame in order, stamped with its recorded capture times.
capture::FileSourceOptions copyOptions(const std::string& input) {
  capture::FileSourceOptions f;
  f.path = input;
  f.realtime = false;
  f.wait_for_consumer = true;
  f.loop = false;
  return f;
}

// The camera camera.source names (the registry's, as for every command), or the --input copy.
core::Result<std::unique_ptr<core::StereoSource>> openRecordSource(const AppConfig& config,
                                                                   const RecordOptions& opt) {
  if (!opt.input.empty()) return capture::makeFileSource(copyOptions(opt.input));
  CameraRequest request;
  request.use = CameraUse::kRecord;
  auto opened = openCamera(config, request);
  if (!opened) return opened.error();
  return std::move(opened->source);
}

// Where the session's notes go: the status line rewritten in place on stderr, warnings to the log.
void printNote(capture::NoteLevel level, const std::string& line) {
  if (level == capture::NoteLevel::kWarning)
    spdlog::warn("{}", line);
  else
    std::fprintf(stderr, "\r%s   ", line.c_str());
}

int exitCode(capture::RecordOutcome outcome) {
  switch (outcome) {
    case capture::RecordOutcome::kRecorded:
      return 0;
    case capture::RecordOutcome::kWriteFailed:
      return kExitWriteFailed;
    case capture::RecordOutcome::kNoFrames:
      return kExitNoFrames;
    case capture::RecordOutcome::kSourceFailed:
      return kExitSourceFailed;
  }
  return kExitWriteFailed;
}

int record(const LoadedConfig& loaded, const RecordOptions& opt) {
  auto source = openRecordSource(loaded.config, opt);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return kExitBadSource;
  }
  auto recorder = capture::Recorder::open(opt.output, loaded.config.camera.fps_hz);
  if (!recorder) {
    spdlog::error("{}", recorder.error().message);
    return kExitWriteFailed;
  }
  spdlog::info("recording {} to {} (Ctrl-C to finish)", (*source)->name(), opt.output);
  const capture::RecordLimits limits{opt.max_frames, opt.duration_s, opt.no_signal_timeout_s};
  const auto session = capture::recordFromSource(**source, **recorder, limits, printNote);
  std::fprintf(stderr, "\n");
  for (const std::string& e : session.errors) spdlog::error("{}", e);
  spdlog::info("recorded {} frames to {} ({} dropped by the mailbox){}", session.written,
               opt.output, session.dropped,
               session.cut_short ? ", cut short by the failed write" : "");
  if (session.outcome == capture::RecordOutcome::kNoFrames)
    spdlog::error("no frames recorded: source {} {}{}", (*source)->name(),
                  core::sourceStateName(session.last.state),
                  session.last.reason.empty() ? "" : " (" + session.last.reason + ")");
  return exitCode(session.outcome);
}

}  // namespace

void addRecordCommand(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<RecordOptions>();
  auto* cmd = app.add_subcommand(
      "record",
      "Record the [camera] source (or copy a recording) losslessly: FFV1 .mkv or a PNG folder, "
      "with a timestamps CSV");
  cmd->add_option("output", opt->output,
                  "Output: NAME.mkv (FFV1 in Matroska) or a folder (PNG sequence)")
      ->required();
  cmd->add_option("--input", opt->input,
                  "Copy this recording instead of the [camera] source: every frame once, with "
                  "its original capture times and frame rate");
  cmd->add_option("--frames", opt->max_frames, "Stop after this many frames (0: until Ctrl-C)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1'000'000'000}));
  cmd->add_option("--duration-s", opt->duration_s, "Stop after this many seconds (0: until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  cmd->add_option("--no-signal-timeout-s", opt->no_signal_timeout_s,
                  "Give up when the source has no signal this long, before or between frames "
                  "(0: wait for ever)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 86400.0));
  cmd->callback([&ctx, opt] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = record(*loaded, *opt);
  });
}

}  // namespace periscope::app
