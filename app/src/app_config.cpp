// app/src/app_config.cpp — binds each part's config section into one AppConfig.
#include "app/src/app_config.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>

#include "robotlink/safety_limiter.h"
#include "teleop/head_mapping.h"

namespace periscope::app {

void bindAppConfig(core::ConfigBinder& b, AppConfig& c) {
  auto log = b.section("log", "Logging");
  log.choice("level", c.log.level, {"trace", "debug", "info", "warn", "error", "off"},
             "Log level (the --log-level flag overrides it)");
  auto run =
      b.section("run", "How `periscope run` wires the parts (see also [robot], [camera], [pose])");
  run::bindRunConfig(run, c.run);
  auto telemetry = b.section("telemetry", "Telemetry of a run: run.mcap (docs/telemetry.md)");
  core::bindTelemetryConfig(telemetry, c.telemetry);
  auto pose = b.section("pose", "Where the operator's head pose comes from");
  tracking::bindPoseConfig(pose, c.pose);
  auto prediction = b.section("prediction", "Head pose extrapolation over the loop's delay");
  tracking::bindPredictionConfig(prediction, c.prediction);
  auto mapping =
      b.section("mapping", "Head pose to camera target in the robot base (docs/frames.md)");
  teleop::bindMappingConfig(mapping, c.mapping);
  auto safety = b.section("safety", "Limits every robot target passes through");
  robotlink::bindSafetyConfig(safety, c.safety);
  teleop::bindEnableConfig(safety, c.enable);
  auto camera = b.section("camera", "Stereo camera source (capture part)");
  capture::bindCaptureConfig(camera, c.camera);
  auto display =
      b.section("display", "Where frames are shown: the headset's monitor, a window, or offscreen");
  renderer::bindDisplayConfig(display, c.display);
  auto hmd = b.section("hmd", "Headset lens profile and its tuning overrides");
  renderer::bindHmdConfig(hmd, c.hmd);
  auto rend =
      b.section("renderer", "Lens pre-distortion pass: shaders, edge fade, stereo alignment");
  renderer::bindRendererConfig(rend, c.renderer);
  auto audio = b.section("audio", "Stereo microphone passthrough (PortAudio)");
  audio::bindAudioConfig(audio, c.audio);
  auto robot =
      b.section("robot", "The controller link: RAPID socket, EGM or the virtual controller");
  robotlink::bindRobotConfig(robot, c.robot);
  auto network = b.section(
      "network", "Remote operation: the robot node streams camera video to the headset (RTP)");
  network::bindNetworkConfig(network, c.network);
}

double cameraOffsetMm(const AppConfig& c) {
  const auto& o = c.mapping.camera_offset_mm;
  return std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
}

std::vector<std::string> unlockedLimits(const AppConfig& c) {
  if (!c.safety.allow_unsafe_limits) return {};
  return robotlink::unsafeLimitProblems(c.safety, cameraOffsetMm(c));
}

void validate(const AppConfig& c, core::ConfigErrors& errors) {
  tracking::validate(c.pose, errors);
  tracking::validate(c.prediction, errors);
  teleop::validate(c.mapping, errors);
  robotlink::validate(c.safety, errors);
  robotlink::validateLimits(c.safety, cameraOffsetMm(c), errors);
  capture::validate(c.camera, errors);
  audio::validate(c.audio, errors);
  robotlink::validate(c.robot, errors);
  network::validate(c.network, errors);
  core::validate(c.telemetry, errors);

  errors.require(!c.run.engage_at_start || c.robot.mode == robotlink::RobotMode::kSim,
                 "run.engage_at_start",
                 "true is refused with robot.mode = \"" +
                     std::string(core::enumName(robotlink::kRobotModeNames, c.robot.mode)) +
                     "\": a real arm starts held; engage it with the E key once you are ready");
  const std::string enable_problem = teleop::enableChoiceProblem(
      c.enable.enable, c.robot.mode == robotlink::RobotMode::kSim,
      std::string(core::enumName(robotlink::kRobotModeNames, c.robot.mode)));
  errors.require(enable_problem.empty(), "safety.enable", enable_problem);
  errors.require(c.pose.source != tracking::PoseSourceKind::kOpenXr ||
                     c.display.mode == renderer::DisplayMode::kOpenXr,
                 "pose.source",
                 "\"openxr\" needs display.mode = \"openxr\" (the head comes from the "
                 "display's OpenXR session)");
  // The home camera pose inside the safety box: only meaningful once both are valid alone.
  core::ConfigErrors alone;
  robotlink::validate(c.safety, alone);
  teleop::validate(c.mapping, alone);
  if (alone.empty()) {
    auto mapping = teleop::HeadToRobotMapping::create(c.mapping);
    if (mapping) {
      auto limiter = robotlink::SafetyLimiter::create(c.safety, mapping->T_flange_camera(),
                                                      mapping->homeJoints());
      if (!limiter) errors.add("mapping.home_joints_deg", limiter.error().message);
    }
  }
}

core::Status requirePrivateIfSecret(const std::filesystem::path& file, const toml::table& input) {
  const auto passphrase = input["network"]["srt_passphrase"].value<std::string>();
  if (!passphrase || passphrase->empty()) return {};
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return {};  // loadConfigFile has just read it
  if ((st.st_mode & 077) == 0) return {};
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(st.st_mode & 07777));
  return core::Error{"config file " + file.string() +
                     " holds network.srt_passphrase and has mode " + mode +
                     ": other users can read the key (as ssh refuses such a private key, so "
                     "does periscope). chmod 600 it, or give the passphrase in the environment "
                     "variable " +
                     network::kSrtPassphraseEnv};
}

core::Status validateAppConfig(const AppConfig& c) {
  core::ConfigErrors errors;
  validate(c, errors);
  return errors.status();
}

core::Result<LoadedConfig> loadAppConfig(const std::optional<std::filesystem::path>& file,
                                         const std::vector<std::string>& overrides) {
  toml::table input;
  if (file) {
    auto loaded = core::loadConfigFile(*file);
    if (!loaded) return loaded.error();
    input = std::move(*loaded);
    if (auto st = requirePrivateIfSecret(*file, input); !st) return st.error();
  }
  for (const auto& o : overrides) {
    if (auto st = core::applyConfigOverride(input, o); !st) return st.error();
  }
  LoadedConfig out;
  core::ConfigBinder binder(&input);
  bindAppConfig(binder, out.config);
  // The binders' problems (types, ranges, unknown keys) and the cross-field ones, all at once.
  core::ConfigErrors errors;
  for (const auto& p : binder.problems()) errors.add(p, "");
  validate(out.config, errors);
  if (auto st = errors.status(); !st) {
    std::string where = file ? " (" + file->string() + ")" : "";
    return core::Error{st.error().message + where};
  }
  out.effective = binder.effective();
  return out;
}

std::string exampleConfigToml() {
  AppConfig defaults;
  core::ConfigBinder binder(nullptr);
  bindAppConfig(binder, defaults);
  return "# periscope.toml — every key Periscope reads, with its default. Generated by\n"
         "# `periscope config --example`; a test keeps this file and the code in step.\n"
         "# Units are in the key names (_ms, _mm, _deg, _px, _hz).\n\n" +
         binder.exampleToml();
}

std::string effectiveConfigToml(const AppConfig& config) {
  AppConfig copy = config;  // the binder takes references it could write through
  core::ConfigBinder binder(nullptr);
  bindAppConfig(binder, copy);
  return binder.exampleToml();
}

}  // namespace periscope::app
