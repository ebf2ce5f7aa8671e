// app/src/cmd_render.cpp — `periscope render`: recorded frames through the distortion, offline.
//
// The command line and the wiring: capture's frame files (capture/frame_files.h) feed the
// renderer's offline engine (renderer/offline_render.h), whose frame timings become frames.csv
// rows (teleop/frame_record.h). The camera model is a calibration file (--camera, else
// camera.calibration_file) or, without one, the approximate Ovrvision default.
#include <spdlog/spdlog.h>

#include <iostream>

#include "app/src/commands.h"
#include "capture/calibration_file.h"
#include "capture/frame_files.h"
#include "core/telemetry.h"
#include "renderer/offline_render.h"
#include "teleop/frame_record.h"

namespace periscope::app {
namespace {

struct RenderOptions {
  renderer::OfflineRenderOptions engine;
  std::string input;
  std::string camera;  // empty: camera.calibration_file from the configuration
  std::string hmd;     // empty: hmd.profile from the configuration
  std::string out;
  std::string compare;
  std::string telemetry;
  bool allow_truncated = false;
};

// Exit codes: the one place a render's outcome becomes a number (runRender).
constexpr int kExitFailed = 1;     // an input, output, GL or comparison step failed
constexpr int kExitBadSetup = 2;   // the options or the camera model cannot make a render
constexpr int kExitBelowPsnr = 3;  // --compare: a frame below --min-psnr

// --input through capture's reader.
class InputFrames : public renderer::OfflineFrames {
 public:
  InputFrames(capture::FrameFileReader reader, std::string input)
      : reader_(std::move(reader)), input_(std::move(input)) {}
  core::Result<bool> next(core::StereoFrame& frame) override { return reader_.next(frame); }
  std::string describe(int index) const override { return reader_.describe(index); }
  std::string truncation() const override { return reader_.truncation(); }
  std::string name() const override { return "input '" + input_ + "'"; }

 private:
  capture::FrameFileReader reader_;
  std::string input_;
};

// --out through capture's writer; --telemetry: frames.csv with the run loop's columns.
class OutputFiles : public renderer::OfflineSink {
 public:
  OutputFiles(const std::string& out, const renderer::OfflinePlan& plan) : writer_(out) {
    // An offline frame has no head pose, robot, capture clock or swap, so those columns are 0
    // and the arm is not holding; view_q* is the left eye's --rotation.
    record_.view = Eigen::Quaterniond(plan.view.delta_R[0]);
    record_.reprojection = !plan.view.delta_R[0].isIdentity();
    record_.correction_deg = core::radToDeg(Eigen::AngleAxisd(plan.view.delta_R[0]).angle());
    record_.hold = false;
  }
  core::Status openTelemetry(const std::string& dir) {
    if (dir.empty()) return {};
    // frames.csv, the file this option has always written (docs/telemetry.md).
    core::TelemetryOptions options;
    options.format = core::TelemetryFormat::kCsv;
    auto w = core::TelemetryWriter::open(dir, options);
    if (!w) return w.error();
    telemetry_ = std::move(*w);
    auto s = telemetry_->addStream<teleop::FrameRecord>("frames");
    if (!s) return s.error();
    frames_ = *s;
    return {};
  }
  core::Status write(int index, const core::StereoFrame& display) override {
    return writer_.write(display, index);
  }
  void record(const renderer::OfflineFrameStats& stats) override {
    if (!frames_) return;
    record_.display_index = record_.camera_seq_index = stats.index;
    record_.upload_ms = stats.upload_ms;
    record_.draw_ms = stats.draw_ms;
    record_.gpu_ms = stats.gpu_ms;
    frames_->pushRecord(record_);
  }

 private:
  capture::FrameFileWriter writer_;
  std::unique_ptr<core::TelemetryWriter> telemetry_;
  core::TelemetryStream* frames_ = nullptr;
  teleop::FrameRecord record_;
};

// --compare: a folder of frame_NNNN.png.
class CompareFolder : public renderer::OfflineReference {
 public:
  explicit CompareFolder(std::string folder) : folder_(std::move(folder)) {}
  core::Status frame(int index, core::StereoFrame& out) override {
    return capture::readFolderFrame(folder_, index, out);
  }
  std::string describe(int index) const override {
    return "frame " + std::to_string(index) + " (" +
           (std::filesystem::path(folder_) / capture::frameFileName(index)).string() + ")";
  }

 private:
  std::string folder_;
};

// The options and configuration as the engine's plan; a calibration file (YAML from
// `periscope calibrate`, or an Ovrvision Pro .xml for the configured frame size), else the
// approximate default.
core::Result<renderer::OfflinePlan> planRender(RenderOptions& o, const AppConfig& cfg) {
  o.engine.hmd = cfg.hmd;
  if (auto kind = core::enumValue(renderer::kHmdProfileNames, o.hmd)) o.engine.hmd.profile = *kind;
  o.engine.renderer = cfg.renderer;
  capture::CaptureConfig camera = cfg.camera;
  if (!o.camera.empty()) camera.calibration_file = o.camera;
  const std::string setting = o.camera.empty() ? "camera.calibration_file" : "--camera";
  return renderer::planOfflineRender(o.engine, [&]() -> core::Result<core::StereoCalibration> {
    auto calibration = capture::cameraCalibration(camera);
    // The loader's message names the file; say which setting gave it.
    if (!calibration) return core::Error{setting + ": " + calibration.error().message};
    return calibration;
  });
}

core::Result<renderer::OfflineTally> renderFrames(const RenderOptions& o,
                                                  const renderer::OfflinePlan& plan) {
  auto reader =
      capture::FrameFileReader::open(o.input, plan.setup.frame_w_px, plan.setup.frame_h_px);
  if (!reader) return reader.error();
  InputFrames input(std::move(*reader), o.input);
  if (o.out.empty() && o.compare.empty() && o.telemetry.empty())
    spdlog::warn(
        "nothing will be written: no --out, --compare or --telemetry (rendering only to time it)");
  OutputFiles output(o.out, plan);
  if (auto st = output.openTelemetry(o.telemetry); !st) return st.error();
  CompareFolder compare(o.compare);
  return renderer::renderOffline(plan, o.engine, input, output,
                                 o.compare.empty() ? nullptr : &compare, std::cout);
}

// Prints the summary; returns the exit code of a render that ran to its end.
int reportTally(const RenderOptions& o, const renderer::OfflinePlan& plan,
                const renderer::OfflineTally& tally) {
  const bool truncated = !tally.truncation.empty();
  if (truncated && o.allow_truncated)
    spdlog::warn("{}; rendered the {} frames before the cut (--allow-truncated)", tally.truncation,
                 tally.count);
  else if (truncated)
    spdlog::error("{}; rendered the {} frames before the cut (--allow-truncated accepts this)",
                  tally.truncation, tally.count);
  renderer::writeOfflineSummary(std::cout, plan, o.engine, tally, !o.compare.empty());
  if (!o.compare.empty() && tally.below > 0) return kExitBelowPsnr;
  return truncated && !o.allow_truncated ? kExitFailed : 0;
}

int runRender(RenderOptions o, const LoadedConfig& loaded) {
  auto plan = planRender(o, loaded.config);
  if (!plan) {
    spdlog::error("{}", plan.error().message);
    return kExitBadSetup;
  }
  auto tally = renderFrames(o, *plan);
  if (!tally) {
    spdlog::error("{}", tally.error().message);
    return kExitFailed;
  }
  return reportTally(o, *plan, *tally);
}

}  // namespace

void addRenderCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "render", "Render recorded frames through the lens pre-distortion offline (headless GL)");
  auto o = std::make_shared<RenderOptions>();
  cmd->add_option("--input", o->input,
                  "Side-by-side frames: a video file, an image pattern (frames/%04d.png) or one "
                  "image")
      ->required();
  cmd->add_option("--camera", o->camera,
                  "Camera calibration: YAML from `periscope calibrate` or ovrvisionpro_conf.xml "
                  "(default: camera.calibration_file, else the approximate Ovrvision model)");
  cmd->add_option("--hmd", o->hmd, "Lens profile (default: hmd.profile)")
      ->check(CLI::IsMember(core::enumSpellings(renderer::kHmdProfileNames)));
  cmd->add_option("--rotation", o->engine.rotation,
                  "Reprojection rotation yaw,pitch,roll in degrees (yaw right, pitch up)");
  cmd->add_option("--out", o->out,
                  "Output: a directory (frame_0000.png, ...) or a video file (.avi, .mp4, .mkv)");
  cmd->add_flag("--reference", o->engine.reference,
                "Render with the CPU reference (double precision) instead of the GPU");
  cmd->add_option("--compare", o->compare,
                  "Directory of frame_NNNN.png to compare with; prints PSNR per frame");
  cmd->add_option("--min-psnr", o->engine.min_psnr_db,
                  "With --compare: exit 3 if any frame is below, dB")
      ->check(CLI::Range(0.0, 200.0));
  cmd->add_option("--display-size", o->engine.display_size,
                  "Render at WIDTHxHEIGHT instead of the profile's resolution (same optics)");
  cmd->add_option("--frames", o->engine.max_frames, "Render at most this many frames (0: all)")
      ->check(CLI::Range(0, 100'000'000));
  cmd->add_flag("--allow-truncated", o->allow_truncated,
                "Exit 0 when a video ends before the frame count its header gives (else 1)");
  cmd->add_option("--telemetry", o->telemetry,
                  "Write frames.csv (docs/telemetry.md) to this directory");
  cmd->footer(
      "Exit status: 0 rendered; 1 an input, output, GL or --compare step failed (or a video "
      "ended early without --allow-truncated); 2 the options or the camera model cannot make a "
      "render; 3 a frame below --min-psnr.");
  cmd->callback([&ctx, o] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = runRender(*o, *loaded);
  });
}

}  // namespace periscope::app
