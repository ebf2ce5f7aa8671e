// app/src/cmd_record.cpp — `periscope record`: the configured camera source (or a recording, with
// --input) to a lossless file (FFV1/Matroska or PNG sequence) plus a timestamps CSV, until
// Ctrl-C, a limit, the source's end, or a failure that is reported with what was kept.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "app/src/camera_registry.h"
#include "app/src/commands.h"
#include "capture/file_source.h"
#include "capture/recorder.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stop_signal.h"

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

int record(const LoadedConfig& loaded, const RecordOptions& opt) {
  const auto& cam = loaded.config.camera;
  auto source = openRecordSource(loaded.config, opt);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return kExitBadSource;
  }
  auto recorder = capture::Recorder::open(opt.output, cam.fps_hz);
  if (!recorder) {
    spdlog::error("{}", recorder.error().message);
    return kExitWriteFailed;
  }
  core::FrameMailbox mailbox;
  (*source)->start(mailbox);
  spdlog::info("recording {} to {} (Ctrl-C to finish)", (*source)->name(), opt.output);
  core::StereoFrame frame;
  const core::TimestampNs start = core::Clock::nowNs();
  auto last_print = start;
  core::TimestampNs signal_seen_ns = start;  // last moment the source was running (or started)
  std::int64_t last_frames = 0;
  std::string warned;
  int rc = 0;
  std::string failure;  // why the source let us down, for the summary
  const auto writeFrame = [&]() -> bool {
    if ((*recorder)->framesWritten() == 0) {
      // The container declares the source's own rate (a recording's, not camera.fps_hz).
      const double rate_hz = (*source)->status().frame_rate_hz;
      if (rate_hz >= 1 && rate_hz <= 1000) (void)(*recorder)->setFrameRate(rate_hz);
    }
    if (auto st = (*recorder)->write(frame); !st) {
      spdlog::error("{}", st.error().message);
      rc = kExitWriteFailed;
      return false;
    }
    return true;
  };
  while (!core::stopRequested()) {
    const core::TimestampNs now = core::Clock::nowNs();
    const double elapsed_s = core::nsToS(now - start);
    if (opt.duration_s > 0 && elapsed_s >= opt.duration_s) break;
    if (opt.max_frames > 0 && (*recorder)->framesWritten() >= opt.max_frames) break;
    if (now - last_print >= 500 * core::kNsPerMs) {
      const auto shown = (*source)->status();
      const std::int64_t frames = (*recorder)->framesWritten();
      const double dt = core::nsToS(now - last_print);
      std::fprintf(stderr, "\rrecord: %lld frames, %.1f fps, %llu dropped, source %s%s%s   ",
                   static_cast<long long>(frames), (frames - last_frames) / dt,
                   static_cast<unsigned long long>(mailbox.droppedCount()),
                   core::sourceStateName(shown.state), shown.reason.empty() ? "" : ": ",
                   shown.reason.c_str());
      last_print = now;
      last_frames = frames;
    }
    if (mailbox.takeNewest(frame)) {
      signal_seen_ns = now;
      if (!writeFrame()) break;
      continue;
    }
    const core::SourceStatus status = (*source)->status();
    if (!status.warning.empty() && status.warning != warned) {
      spdlog::warn("{}: {}", (*source)->name(), status.warning);
      warned = status.warning;
    }
    if (status.state == core::SourceState::kEnded || status.state == core::SourceState::kFailed) {
      // The source publishes its last frame before it changes state: take it first.
      if (mailbox.takeNewest(frame) && !writeFrame()) break;
      if (status.state == core::SourceState::kFailed) {
        failure = "source " + (*source)->name() + " failed: " + status.reason;
        rc = kExitSourceFailed;
      }
      break;
    }
    if (status.state == core::SourceState::kRunning) {
      signal_seen_ns = now;
    } else if (opt.no_signal_timeout_s > 0 &&
               core::nsToS(now - signal_seen_ns) >= opt.no_signal_timeout_s) {
      failure = fmt::format(
          "no signal from {} for {:.1f} s: {}", (*source)->name(), opt.no_signal_timeout_s,
          status.reason.empty() ? core::sourceStateName(status.state) : status.reason);
      rc = kExitSourceFailed;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  // What the source last said, read before stop() resets it.
  const core::SourceStatus last = (*source)->status();
  (*source)->stop();
  if (auto st = (*recorder)->finish(); !st) {
    spdlog::error("{}", st.error().message);
    rc = kExitWriteFailed;
  }
  std::fprintf(stderr, "\n");
  const std::int64_t written = (*recorder)->framesWritten();
  if (!failure.empty()) spdlog::error("{}", failure);
  spdlog::info("recorded {} frames to {} ({} dropped by the mailbox){}", written, opt.output,
               mailbox.droppedCount(),
               (*recorder)->failed() ? ", cut short by the failed write" : "");
  if (written == 0 && rc == 0) {
    spdlog::error("no frames recorded: source {} {}{}", (*source)->name(),
                  core::sourceStateName(last.state),
                  last.reason.empty() ? "" : " (" + last.reason + ")");
    rc = kExitNoFrames;
  }
  return rc;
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
