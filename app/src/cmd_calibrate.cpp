// app/src/cmd_calibrate.cpp — `periscope calibrate`: stereo calibration from chessboard views in a
// recording or the live [camera] source, written as the YAML the renderer reads; or an import
// of the Ovrvision Pro SDK's ovrvisionpro_conf.xml. The views are collected and calibrated by
// capture's session (capture/calibration_session.h); this file opens the source and reports.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "app/src/camera_registry.h"
#include "app/src/cli_choice.h"
#include "app/src/commands.h"
#include "capture/calibration_file.h"
#include "capture/calibration_session.h"
#include "capture/file_source.h"

namespace periscope::app {

namespace {

// --model spells radial-tangential with a hyphen (calibration files: radial_tangential).
constexpr core::EnumNames<core::DistortionModel, 2> kLensModelFlagNames{
    {{"fisheye", core::DistortionModel::kFisheye},
     {"radial-tangential", core::DistortionModel::kRadialTangential}}};

// Exit codes (docs/recording.md): 1 output or input failure, 2 bad source configuration, 3 too
// few usable views or calibration failed.
constexpr int kExitInputFailed = 1;

struct CalibrateOptions {
  std::string input;  // recording; empty: live source from [camera]
  std::string output = "calibration.yaml";
  std::string import_ovrvision;  // ovrvisionpro_conf.xml to convert instead
  int inner_columns = 9;
  int inner_rows = 6;
  double square_mm = 25;
  core::DistortionModel model = core::DistortionModel::kFisheye;
  int views = 25;
  int every_ms = 700;  // live: time between view attempts, so the board can move
  double max_edge_rise_px = 4.0;
};

int importOvrvision(const LoadedConfig& loaded, const CalibrateOptions& opt) {
  const auto& cam = loaded.config.camera;
  auto c = capture::importOvrvisionProConf(opt.import_ovrvision, cam.width_px / 2, cam.height_px);
  if (!c) {
    spdlog::error("{}", c.error().message);
    return 1;
  }
  if (auto st = capture::saveStereoCalibration(*c, opt.output); !st) {
    spdlog::error("{}", st.error().message);
    return 1;
  }
  spdlog::info("imported {} for {}x{} eyes into {}", opt.import_ovrvision, cam.width_px / 2,
               cam.height_px, opt.output);
  return 0;
}

// Where the views come from: the camera camera.source names (the registry's, as for every
// command), or --input played once, every recorded view in order.
core::Result<std::unique_ptr<core::StereoSource>> openViewSource(const AppConfig& config,
                                                                 const CalibrateOptions& opt) {
  if (opt.input.empty()) {
    CameraRequest request;
    request.use = CameraUse::kCalibrate;
    auto opened = openCamera(config, request);
    if (!opened) return opened.error();
    return std::move(opened->source);
  }
  capture::FileSourceOptions f;
  f.path = opt.input;
  f.realtime = false;
  f.wait_for_consumer = true;  // every recorded view is checked
  f.loop = false;
  return capture::makeFileSource(f);
}

// Where the session's notes go: each view tried a line on stderr, warnings to the log.
void printNote(capture::NoteLevel level, const std::string& line) {
  if (level == capture::NoteLevel::kWarning)
    spdlog::warn("{}", line);
  else
    std::fprintf(stderr, "%s\n", line.c_str());
}

capture::CalibrationSessionOptions sessionOptions(const CalibrateOptions& opt,
                                                  const core::StereoSource& source) {
  capture::CalibrationSessionOptions s;
  s.board = capture::BoardSpec{opt.inner_columns, opt.inner_rows, opt.square_mm};
  s.limits.max_edge_rise_px = opt.max_edge_rise_px;
  s.model = opt.model;
  s.views = opt.views;
  s.live = opt.input.empty();
  s.every_ms = opt.every_ms;
  s.source_label = s.live ? source.name() : opt.input;
  return s;
}

int calibrate(const LoadedConfig& loaded, const CalibrateOptions& opt) {
  if (!opt.import_ovrvision.empty()) return importOvrvision(loaded, opt);
  std::error_code ec;
  if (!opt.input.empty() && !std::filesystem::exists(opt.input, ec) &&
      opt.input.find('%') == std::string::npos) {
    spdlog::error("input {} does not exist", opt.input);
    return kExitInputFailed;
  }
  auto source = openViewSource(loaded.config, opt);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return 2;
  }
  const capture::CalibrationSessionOptions session_options = sessionOptions(opt, **source);
  spdlog::info(
      "calibrating from {}: board {}x{} inner corners, {} mm squares, {} model; want {} views",
      (*source)->name(), opt.inner_columns, opt.inner_rows, opt.square_mm,
      core::enumName(kLensModelFlagNames, opt.model), opt.views);
  const auto session = capture::calibrateFromSource(**source, session_options, printNote);
  if (session.outcome != capture::CalibrationOutcome::kCalibrated) {
    spdlog::error("{}", session.error);
    return session.outcome == capture::CalibrationOutcome::kSourceFailed ? kExitInputFailed : 3;
  }
  if (auto st = capture::saveStereoCalibration(session.calibration, opt.output); !st) {
    spdlog::error("{}", st.error().message);
    return 1;
  }
  spdlog::info("{}; wrote {}", capture::calibrationSummary(session), opt.output);
  if (session.calibration.rms_px > 0.5)
    spdlog::warn("RMS above 0.5 px: check focus, board flatness and the square size");
  return 0;
}

}  // namespace

void addCalibrateCommand(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate", "Stereo calibration from chessboard views (recording or live camera) to YAML");
  cmd->add_option("--input", opt->input,
                  "Recording to read views from (default: the live [camera] source)");
  cmd->add_option("-o,--output", opt->output, "Calibration YAML to write")->capture_default_str();
  cmd->add_option("--import-ovrvision", opt->import_ovrvision,
                  "Convert an Ovrvision Pro ovrvisionpro_conf.xml (for the [camera] size) instead")
      ->check(CLI::ExistingFile);
  cmd->add_option("--columns", opt->inner_columns, "Inner corners per board row")
      ->capture_default_str()
      ->check(CLI::Range(3, 50));
  cmd->add_option("--rows", opt->inner_rows, "Inner corners per board column")
      ->capture_default_str()
      ->check(CLI::Range(3, 50));
  cmd->add_option("--square-mm", opt->square_mm, "Board square size in millimetres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--model", opt->model, "Lens model: fisheye (default) or radial-tangential")
      ->transform(CLI::CheckedTransformer(enumMap(kLensModelFlagNames)));
  cmd->add_option("--views", opt->views, "Views to collect")
      ->capture_default_str()
      ->check(CLI::Range(4, 500));
  cmd->add_option("--every-ms", opt->every_ms, "Live source: wait between view attempts")
      ->capture_default_str()
      ->check(CLI::Range(0, 60000));
  cmd->add_option("--max-edge-rise-px", opt->max_edge_rise_px, "Reject views blurrier than this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([&ctx, opt] {
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    ctx.exit_code = calibrate(*loaded, *opt);
  });
}

}  // namespace periscope::app
