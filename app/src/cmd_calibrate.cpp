// app/src/cmd_calibrate.cpp — `periscope calibrate`: stereo calibration from chessboard views in a
// recording or the live [camera] source, written as the YAML the renderer reads; or an import
// of the Ovrvision Pro SDK's ovrvisionpro_conf.xml.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "app/src/camera_registry.h"
#include "app/src/cli_choice.h"
#include "app/src/commands.h"
#include "capture/board_calibration.h"
#include "capture/calibration_file.h"
#include "capture/file_source.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stop_signal.h"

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

int calibrate(const LoadedConfig& loaded, const CalibrateOptions& opt) {
  if (!opt.import_ovrvision.empty()) return importOvrvision(loaded, opt);
  const bool live = opt.input.empty();
  std::error_code ec;
  if (!live && !std::filesystem::exists(opt.input, ec) &&
      opt.input.find('%') == std::string::npos) {
    spdlog::error("input {} does not exist", opt.input);
    return kExitInputFailed;
  }
  auto source = openViewSource(loaded.config, opt);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return 2;
  }
  const capture::BoardSpec board{opt.inner_columns, opt.inner_rows, opt.square_mm};
  capture::ViewCheckLimits limits;
  limits.max_edge_rise_px = opt.max_edge_rise_px;
  const auto model = opt.model;
  core::FrameMailbox mailbox;
  (*source)->start(mailbox);
  spdlog::info(
      "calibrating from {}: board {}x{} inner corners, {} mm squares, {} model; want {} views",
      (*source)->name(), board.inner_columns, board.inner_rows, board.square_mm,
      core::enumName(kLensModelFlagNames, opt.model), opt.views);
  std::vector<capture::BoardView> left, right;
  std::vector<int> view_numbers;  // the "view N" each accepted pair was announced as
  core::StereoFrame frame;
  int tried = 0;
  core::TimestampNs next_try = core::Clock::nowNs();
  std::string shown_state;  // live: the last no-signal state printed, so it is said once
  bool frame_pending = false;
  for (;;) {
    if (core::stopRequested() || static_cast<int>(left.size()) >= opt.views) break;
    if (!frame_pending && !mailbox.takeNewest(frame)) {
      const auto st = (*source)->status();
      if (st.state == core::SourceState::kEnded || st.state == core::SourceState::kFailed) {
        // The last frame is published before the state changes.
        if (mailbox.takeNewest(frame)) {
          frame_pending = true;
          continue;
        }
        if (st.state == core::SourceState::kFailed) {
          (*source)->stop();
          spdlog::error("{}: {}", live ? (*source)->name() : "input " + opt.input, st.reason);
          return kExitInputFailed;
        }
        break;
      }
      if (st.state == core::SourceState::kNoSignal) {
        const std::string line = core::sourceStateName(st.state) + std::string(": ") + st.reason;
        if (line != shown_state) spdlog::warn("{}: {} (waiting)", (*source)->name(), line);
        shown_state = line;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    frame_pending = false;
    if (live && core::Clock::nowNs() < next_try) continue;
    next_try = core::Clock::nowNs() + opt.every_ms * core::kNsPerMs;
    ++tried;
    auto l = capture::detectBoardInEye(frame, 0, board, limits);
    auto r = capture::detectBoardInEye(frame, 1, board, limits);
    if (l && r) {
      left.push_back(*l);
      right.push_back(*r);
      view_numbers.push_back(tried);
      std::fprintf(stderr, "view %d accepted (%zu/%d), edge rise %.2f / %.2f px\n", tried,
                   left.size(), opt.views, l->edge_rise_px, r->edge_rise_px);
    } else {
      std::fprintf(stderr, "view %d rejected: %s\n", tried,
                   (!l ? "left: " + l.error().message : "right: " + r.error().message).c_str());
    }
  }
  (*source)->stop();
  if (left.size() < 4) {
    spdlog::error("only {} usable views of {} tried; need at least 4 (25 recommended)", left.size(),
                  tried);
    return 3;
  }
  auto result =
      capture::calibrateStereo(left, right, board, frame.eyeWidthPx(), frame.height_px, model);
  if (!result) {
    spdlog::error("{}", result.error().message);
    return 3;
  }
  for (const auto& d : result->dropped)
    spdlog::warn("view {} dropped: {}", view_numbers[d.index], d.reason);
  core::StereoCalibration* c = &result->calibration;
  const std::size_t used = left.size() - result->dropped.size();
  c->origin = "periscope calibrate, " + std::to_string(used) + " views of " +
              (live ? (*source)->name() : opt.input);
  if (auto st = capture::saveStereoCalibration(*c, opt.output); !st) {
    spdlog::error("{}", st.error().message);
    return 1;
  }
  spdlog::info(
      "stereo RMS {:.3f} px over {} views (left eye {:.3f} px, right eye {:.3f} px){}; left fx "
      "{:.1f} cx {:.1f}, right fx {:.1f} cx {:.1f}, baseline {:.1f} mm; wrote {}",
      c->rms_px, used, c->left_rms_px, c->right_rms_px,
      result->dropped.empty() ? "" : fmt::format(", {} dropped", result->dropped.size()),
      c->left.intrinsics.fx_px, c->left.intrinsics.cx_px, c->right.intrinsics.fx_px,
      c->right.intrinsics.cx_px, c->right_from_left_mm.norm(), opt.output);
  if (c->rms_px > 0.5)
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
