// app/src/app_config.h — the whole configuration: every part's section, loaded and validated once.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/src/run_config.h"
#include "audio/audio_config.h"
#include "capture/capture_config.h"
#include "core/config.h"
#include "core/result.h"
#include "core/telemetry_config.h"
#include "network/network_config.h"
#include "renderer/renderer_config.h"
#include "robotlink/robotlink_config.h"
#include "teleop/enable_config.h"
#include "teleop/mapping_config.h"
#include "tracking/tracking_config.h"

namespace periscope::app {

struct LogConfig {
  std::string level = "info";  // trace, debug, info, warn, error, off
};

struct AppConfig {
  LogConfig log;
  run::RunConfig run;
  core::TelemetryConfig telemetry;
  tracking::PoseConfig pose;
  tracking::PredictionConfig prediction;
  teleop::MappingConfig mapping;
  robotlink::SafetyConfig safety;
  teleop::EnableConfig enable;  // [safety]'s enable and video-stall keys
  capture::CaptureConfig camera;
  renderer::DisplayConfig display;
  renderer::HmdConfig hmd;
  renderer::RendererConfig renderer;
  audio::AudioConfig audio;
  network::NetworkConfig network;
  robotlink::RobotConfig robot;
};

void bindAppConfig(core::ConfigBinder& b, AppConfig& c);
// Every part's validate() and the rules between parts (engage at start and safety.enable =
// "toggle" only with the sim, an
// OpenXR head only with the OpenXR display, the home pose inside the safety box, ...): every
// problem found, each naming its keys.
void validate(const AppConfig& c, core::ConfigErrors& errors);
// The same as one status: "invalid configuration:" and one line per problem.
core::Status validateAppConfig(const AppConfig& c);
// The camera's optical centre's distance from the flange (mapping.camera_offset_mm), mm.
double cameraOffsetMm(const AppConfig& c);
// With safety.allow_unsafe_limits: each limit beyond the arm (robotlink::unsafeLimitProblems),
// warned at start and shown in red on the HUD; empty otherwise.
std::vector<std::string> unlockedLimits(const AppConfig& c);

struct LoadedConfig {
  AppConfig config;
  toml::table effective;  // every key with the value in force
};

// A config file holding network.srt_passphrase must be readable by its owner only (mode 0600 or
// stricter); an error names the file and its mode.
core::Status requirePrivateIfSecret(const std::filesystem::path& file, const toml::table& input);

// Defaults, then `file` (if given), then each `key=value` override, then validation: the
// binders' problems and validate()'s, all in one error. Nothing has started yet.
core::Result<LoadedConfig> loadAppConfig(const std::optional<std::filesystem::path>& file,
                                         const std::vector<std::string>& overrides);

// The documented example configuration (what periscope.toml in the repository holds).
std::string exampleConfigToml();
// `config` as TOML, every key with its value (what a run records on /run/config).
std::string effectiveConfigToml(const AppConfig& config);

}  // namespace periscope::app
