// app/src/cmd_run.cpp — `periscope run`: the whole motion-to-photon loop in one process.
#include <spdlog/spdlog.h>

#include <iostream>

#include "app/src/cli_choice.h"
#include "app/src/commands.h"
#include "app/src/run/run_session.h"

namespace periscope::app {

void addRunCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "run", "Run the teleoperation loop: head pose -> robot -> camera -> display, plus audio");
  struct Flags {
    bool headless = false, windowed = false, engage = false, no_audio = false;
    bool no_reprojection = false, no_prediction = false;
    double seconds = -1;
    std::string monitor;
    std::optional<renderer::DisplayMode> display;
    std::optional<robotlink::RobotMode> robot;
    std::optional<tracking::PoseSourceKind> pose;
    std::optional<audio::AudioInput> audio;
    std::optional<capture::CameraSource> camera;  // --camera: camera.source
  };
  auto f = std::make_shared<Flags>();
  cmd->add_flag("--headless", f->headless, "Render off-screen (EGL), no window");
  cmd->add_flag("--windowed", f->windowed, "A window instead of fullscreen");
  cmd->add_option("--monitor", f->monitor, "Fullscreen on this monitor (name or index)");
  addChoiceOption(*cmd, "--display", f->display, renderer::kDisplayModeNames,
                  "Display: fullscreen, windowed, headless, or openxr (the OpenXR runtime; it "
                  "renders without a window, so --headless changes nothing there)");
  cmd->add_option("--seconds", f->seconds, "Stop after this many seconds (0: until quit)");
  addChoiceOption(*cmd, "--robot", f->robot, robotlink::kRobotModeNames,
                  "Robot: sim (embedded virtual controller), rapid, egm");
  addCameraOption(*cmd, f->camera,
                  "Camera: virtual (simulated cell), uvc, pair, file, synthetic, network (the "
                  "robot node's stream, [network])");
  addChoiceOption(*cmd, "--pose", f->pose, tracking::kPoseSourceNames,
                  "Head pose: synthetic, openhmd, log, openxr");
  cmd->add_flag("--engage", f->engage, "Engage the arm at start (robot sim only)");
  cmd->add_flag("--no-audio", f->no_audio, "Run without the audio passthrough");
  addChoiceOption(*cmd, "--audio", f->audio, audio::kAudioInputNames,
                  "Audio input: device (audio.input_device) or network (the robot node's "
                  "microphone, [network])");
  cmd->add_flag("--no-reprojection", f->no_reprojection, "Start with reprojection off (key P)");
  cmd->add_flag("--no-prediction", f->no_prediction, "No head pose prediction");
  cmd->callback([&ctx, f] {
    // Flags are shorthands for config keys; they apply after the file and --set.
    auto& o = ctx.overrides;
    if (f->headless) o.push_back("display.mode=headless");
    if (f->windowed) o.push_back("display.mode=windowed");
    if (!f->monitor.empty()) {
      o.push_back("display.mode=fullscreen");
      o.push_back("display.monitor=\"" + f->monitor + "\"");
    }
    if (f->display)  // beats --headless
      o.push_back(enumOverride("display.mode", renderer::kDisplayModeNames, *f->display));
    // An OpenXR headset's head comes from its runtime unless --pose (below) says otherwise.
    if (f->display == renderer::DisplayMode::kOpenXr) o.push_back("pose.source=openxr");
    if (f->seconds >= 0) o.push_back("run.seconds=" + std::to_string(f->seconds));
    if (f->robot) o.push_back(enumOverride("robot.mode", robotlink::kRobotModeNames, *f->robot));
    cameraOverrides(f->camera, o);
    if (f->pose) o.push_back(enumOverride("pose.source", tracking::kPoseSourceNames, *f->pose));
    // Asked for by name: no headset is an error, not a quiet fall back to the synthetic head.
    if (f->pose == tracking::PoseSourceKind::kOpenHmd) o.push_back("pose.openhmd_fallback=false");
    if (f->engage) o.push_back("run.engage_at_start=true");
    if (f->no_audio) o.push_back("audio.enabled=false");
    if (f->audio) o.push_back(enumOverride("audio.input", audio::kAudioInputNames, *f->audio));
    if (f->no_reprojection) o.push_back("run.reprojection=false");
    if (f->no_prediction) o.push_back("run.prediction=false");
    auto loaded = ctx.loadConfig();
    if (!loaded) return;
    std::optional<std::filesystem::path> tuning_file;
    if (ctx.config_file) tuning_file = *ctx.config_file;
    auto summary = run::runPeriscope(loaded->config, {}, tuning_file);
    if (!summary) {
      spdlog::error("{}", summary.error().message);
      ctx.exit_code = 1;
      return;
    }
    std::cout << summary->text() << std::flush;
  });
}

}  // namespace periscope::app
