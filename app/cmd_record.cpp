// app/cmd_record.cpp — `periscope record`: the configured camera source to a lossless file
// (FFV1/Matroska or PNG sequence) plus a timestamps CSV, until Ctrl-C or a limit.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "app/commands.h"
#include "capture/frame_mailbox.h"
#include "capture/open_source.h"
#include "capture/recorder.h"
#include "core/clock.h"
#include "core/stop_signal.h"

namespace periscope::app {

namespace {

struct RecordOptions {
  std::string output;
  std::int64_t max_frames = 0;  // 0: no limit
  double duration_s = 0;        // 0: no limit
};

int record(const LoadedConfig& loaded, const RecordOptions& opt) {
  const auto& cam = loaded.config.camera;
  auto source = capture::openSource(cam);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return 2;
  }
  auto recorder = capture::Recorder::open(opt.output, cam.fps_hz);
  if (!recorder) {
    spdlog::error("{}", recorder.error().message);
    return 1;
  }
  capture::FrameMailbox mailbox;
  (*source)->start(mailbox);
  spdlog::info("recording {} to {} (Ctrl-C to finish)", (*source)->name(), opt.output);
  core::StereoFrame frame;
  const core::TimestampNs start = core::Clock::nowNs();
  auto last_print = start;
  std::int64_t last_frames = 0;
  int rc = 0;
  while (!core::stopRequested()) {
    const core::TimestampNs now = core::Clock::nowNs();
    const double elapsed_s = core::nsToS(now - start);
    if (opt.duration_s > 0 && elapsed_s >= opt.duration_s) break;
    if (opt.max_frames > 0 && (*recorder)->framesWritten() >= opt.max_frames) break;
    if (mailbox.takeNewest(frame)) {
      if (auto st = (*recorder)->write(frame); !st) {
        spdlog::error("{}", st.error().message);
        rc = 1;
        break;
      }
    } else {
      const auto status = (*source)->status();
      if (status.state == capture::SourceState::kEnded) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (now - last_print >= 500 * core::kNsPerMs) {
      const auto status = (*source)->status();
      const std::int64_t frames = (*recorder)->framesWritten();
      const double dt = core::nsToS(now - last_print);
      std::fprintf(stderr, "\rrecord: %lld frames, %.1f fps, %llu dropped, source %s%s%s   ",
                   static_cast<long long>(frames), (frames - last_frames) / dt,
                   static_cast<unsigned long long>(mailbox.droppedCount()),
                   capture::sourceStateName(status.state), status.reason.empty() ? "" : ": ",
                   status.reason.c_str());
      last_print = now;
      last_frames = frames;
    }
  }
  (*source)->stop();
  if (auto st = (*recorder)->finish(); !st) {
    spdlog::error("{}", st.error().message);
    rc = 1;
  }
  std::fprintf(stderr, "\n");
  spdlog::info("recorded {} frames to {} ({} dropped by the mailbox)", (*recorder)->framesWritten(),
               opt.output, mailbox.droppedCount());
  if ((*recorder)->framesWritten() == 0 && rc == 0) {
    spdlog::error("no frames recorded: source {}", (*source)->status().reason);
    rc = 3;
  }
  return rc;
}

}  // namespace

void addRecordCommand(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<RecordOptions>();
  auto* cmd = app.add_subcommand(
      "record",
      "Record the [camera] source losslessly (FFV1 .mkv or a PNG folder) with a timestamps CSV");
  cmd->add_option("output", opt->output,
                  "Output: NAME.mkv (FFV1 in Matroska) or a folder (PNG sequence)")
      ->required();
  cmd->add_option("--frames", opt->max_frames, "Stop after this many frames (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration-s", opt->duration_s, "Stop after this many seconds (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([&ctx, opt] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = record(*loaded, *opt);
  });
}

}  // namespace periscope::app
