// tests/test_config.cpp — config enums and every part's cross-field validate(): all problems at
// once, each naming its key, before anything starts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/src/app_config.h"
#include "test_support.h"

namespace periscope {
namespace {

// The problems validate() found, one line each.
template <class Config>
std::vector<std::string> problems(const Config& c) {
  core::ConfigErrors errors;
  validate(c, errors);
  return errors.lines();
}

// Whether some line starts with `key` (the key the problem names first).
bool names(const std::vector<std::string>& lines, const std::string& key) {
  for (const auto& l : lines)
    if (l.rfind(key, 0) == 0) return true;
  return false;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

TEST(ConfigErrors, ReportsEveryProblemUnderOneHeading) {
  core::ConfigErrors e;
  EXPECT_TRUE(e.status().ok());
  e.add("a.b", "is wrong");
  e.require(true, "a.c", "never said");
  e.require(false, "a.d", "is wrong too");
  ASSERT_FALSE(e.status().ok());
  EXPECT_EQ(e.status().error().message,
            "invalid configuration:\n  a.b: is wrong\n  a.d: is wrong too");
}

TEST(ConfigEnums, TableLooksUpBothWays) {
  using robotlink::RobotMode;
  EXPECT_EQ(core::enumName(robotlink::kRobotModeNames, RobotMode::kEgm), "egm");
  EXPECT_EQ(core::enumValue(robotlink::kRobotModeNames, "rapid"), RobotMode::kRapid);
  EXPECT_FALSE(core::enumValue(robotlink::kRobotModeNames, "ros").has_value());
  EXPECT_EQ(core::enumSpellings(robotlink::kRobotModeNames),
            (std::vector<std::string>{"sim", "rapid", "egm"}));
}

// Every default of every mode survives printing the example and reading it back; every
// spelling of every mode reads as itself and prints as itself.
TEST(ConfigEnums, EveryModeRoundTripsThroughTheExampleConfig) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("periscope_test_example_" + std::to_string(::getpid()) + ".toml");
  { std::ofstream(file) << app::exampleConfigToml(); }
  auto loaded = app::loadAppConfig(file, {});
  std::filesystem::remove(file);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const app::AppConfig defaults;
  const app::AppConfig& c = loaded->config;
  EXPECT_EQ(c.robot.mode, defaults.robot.mode);
  EXPECT_EQ(c.robot.sim.protocol, defaults.robot.sim.protocol);
  EXPECT_EQ(c.pose.source, defaults.pose.source);
  EXPECT_EQ(c.pose.log_mode, defaults.pose.log_mode);
  EXPECT_EQ(c.prediction.model, defaults.prediction.model);
  EXPECT_EQ(c.camera.source, defaults.camera.source);
  EXPECT_EQ(c.camera.file.pacing, defaults.camera.file.pacing);
  EXPECT_EQ(c.display.mode, defaults.display.mode);
  EXPECT_EQ(c.hmd.profile, defaults.hmd.profile);
  EXPECT_EQ(c.audio.mode, defaults.audio.mode);
  EXPECT_EQ(c.audio.resampler, defaults.audio.resampler);
  EXPECT_EQ(c.network.video_codec, defaults.network.video_codec);

  // key, its spellings, and what a valid configuration with that value also needs.
  struct Mode {
    std::string key;
    std::vector<std::string> spellings;
  };
  const std::vector<Mode> modes = {
      {"robot.mode", core::enumSpellings(robotlink::kRobotModeNames)},
      {"robot.sim.protocol", core::enumSpellings(robotlink::kSimProtocolNames)},
      {"pose.source", core::enumSpellings(tracking::kPoseSourceNames)},
      {"pose.log_mode", core::enumSpellings(tracking::kReplayModeNames)},
      {"prediction.model", core::enumSpellings(tracking::kPredictionModelNames)},
      {"camera.source", core::enumSpellings(capture::kCameraSourceNames)},
      {"camera.uvc.pixel_format", core::enumSpellings(capture::kPixelFormatNames)},
      {"camera.uvc.controls.auto_exposure", core::enumSpellings(capture::kControlSwitchNames)},
      {"camera.file.pacing", core::enumSpellings(capture::kFilePacingNames)},
      {"display.mode", core::enumSpellings(renderer::kDisplayModeNames)},
      {"display.openxr_space", core::enumSpellings(renderer::kOpenXrSpaceNames)},
      {"display.openxr_layer", core::enumSpellings(renderer::kOpenXrLayerNames)},
      {"display.openxr_graphics", core::enumSpellings(renderer::kOpenXrGraphicsNames)},
      {"hmd.profile", core::enumSpellings(renderer::kHmdProfileNames)},
      {"audio.host_api", core::enumSpellings(audio::kHostApiNames)},
      {"audio.mode", core::enumSpellings(audio::kStreamModeNames)},
      {"audio.resampler", core::enumSpellings(audio::kResamplerNames)},
      {"network.video_codec", core::enumSpellings(network::kVideoCodecNames)},
      {"network.h264_encoder", core::enumSpellings(network::kH264EncoderNames)},
      {"network.h264_recovery", core::enumSpellings(network::kH264RecoveryNames)},
      {"run.virtual_camera_renderer", core::enumSpellings(app::run::kVirtualCameraRendererNames)},
  };
  // What the other modes need to be valid (a log file, a recording, the OpenXR display).
  const std::vector<std::string> needs = {"pose.log_file=head.csv", "camera.file.path=rec.mkv",
                                          "display.mode=openxr", "network.h264_encoder=x264"};
  for (const auto& m : modes) {
    ASSERT_GE(m.spellings.size(), 2u) << m.key;
    for (const auto& spelling : m.spellings) {
      std::vector<std::string> overrides = needs;
      overrides.push_back(m.key + "=" + spelling);
      auto r = app::loadAppConfig(std::nullopt, overrides);
      ASSERT_TRUE(r.ok()) << m.key << " = " << spelling << ": " << r.error().message;
      const auto* printed = r->effective.at_path(m.key).as_string();
      ASSERT_NE(printed, nullptr) << m.key;
      EXPECT_EQ(printed->get(), spelling) << m.key;
    }
    auto bad = app::loadAppConfig(std::nullopt, {m.key + "=not_a_mode"});
    ASSERT_FALSE(bad.ok()) << m.key;
    EXPECT_NE(bad.error().message.find(m.key + " = 'not_a_mode': expected one of \"" +
                                       m.spellings.front() + "\""),
              std::string::npos)
        << bad.error().message;
  }
}

TEST(ConfigValidate, DefaultsAreValid) {
  EXPECT_TRUE(app::validateAppConfig(app::AppConfig{}).ok())
      << app::validateAppConfig(app::AppConfig{}).error().message;
}

TEST(ConfigValidate, RobotNamesEveryBadKey) {
  robotlink::RobotConfig c;
  c.mode = robotlink::RobotMode::kEgm;
  c.workspace_min_mm = {0, 900, 0};  // y above its max
  c.reconnect_backoff_min_ms = 500;
  c.reconnect_backoff_max_ms = 100;
  c.sim.movel_min_ms = 300;
  c.address = "";
  c.egm_robot_address = "";
  c.sim.start_joints_deg[4] = -130;  // J5 beyond -120
  const auto lines = problems(c);
  EXPECT_EQ(lines.size(), 6u) << joined(lines);
  for (const char* key :
       {"robot.workspace_min_mm", "robot.reconnect_backoff_min_ms", "robot.sim.movel_min_ms",
        "robot.address", "robot.egm_robot_address", "robot.sim.start_joints_deg"})
    EXPECT_TRUE(names(lines, key)) << key << " missing from\n" << joined(lines);
  EXPECT_NE(joined(lines).find("on y ("), std::string::npos) << joined(lines);
  EXPECT_TRUE(problems(robotlink::RobotConfig{}).empty());
}

TEST(ConfigValidate, SafetyNamesEveryBadKey) {
  robotlink::SafetyConfig c;
  c.workspace_min_mm = {800, 500, 250};  // x and y above their max
  c.singularity_slowdown_condition = 90;
  const auto lines = problems(c);
  ASSERT_EQ(lines.size(), 2u) << joined(lines);
  EXPECT_TRUE(names(lines, "safety.workspace_min_mm"));
  EXPECT_NE(lines[0].find("on x, y"), std::string::npos) << lines[0];
  EXPECT_TRUE(names(lines, "safety.singularity_slowdown_condition"));
}

TEST(ConfigValidate, TrackingNamesEveryBadKey) {
  tracking::PoseConfig pose;
  pose.source = tracking::PoseSourceKind::kLog;
  tracking::PredictionConfig prediction;
  prediction.blend_horizons_ms = {90, 30};
  teleop::MappingConfig mapping;
  mapping.home_joints_deg[1] = 150;  // J2 beyond 110
  core::ConfigErrors errors;
  tracking::validate(pose, errors);
  tracking::validate(prediction, errors);
  teleop::validate(mapping, errors);
  const auto& lines = errors.lines();
  ASSERT_EQ(lines.size(), 3u) << joined(lines);
  EXPECT_TRUE(names(lines, "pose.log_file"));
  EXPECT_TRUE(names(lines, "prediction.blend_horizons_ms"));
  EXPECT_TRUE(names(lines, "mapping.home_joints_deg"));
}

TEST(ConfigValidate, CaptureNamesEveryBadKey) {
  capture::CaptureConfig c;
  c.width_px = 1281;
  c.retry_initial_ms = 5000;
  c.retry_max_ms = 1000;
  c.source = capture::CameraSource::kFile;
  auto lines = problems(c);
  ASSERT_EQ(lines.size(), 3u) << joined(lines);
  for (const char* key : {"camera.width_px", "camera.retry_max_ms", "camera.file.path"})
    EXPECT_TRUE(names(lines, key)) << key << " missing from\n" << joined(lines);
  c = {};
  c.source = capture::CameraSource::kPair;
  c.pair.right_device = c.pair.left_device;
  lines = problems(c);
  ASSERT_EQ(lines.size(), 1u) << joined(lines);
  EXPECT_TRUE(names(lines, "camera.pair.right_device"));
}

TEST(ConfigValidate, AudioNamesEveryBadKey) {
  audio::AudioConfig c;
  c.host_api = audio::HostApi::kJack;
  c.jack_client_name = "";
  c.probe_window_ms = 3000;
  c.probe_budget_ms = 1000;
  c.narrow_bandwidth_hz = 0.9;
  c.wide_bandwidth_hz = 0.5;
  const auto lines = problems(c);
  ASSERT_EQ(lines.size(), 3u) << joined(lines);
  for (const char* key :
       {"audio.jack_client_name", "audio.probe_window_ms", "audio.narrow_bandwidth_hz"})
    EXPECT_TRUE(names(lines, key)) << key << " missing from\n" << joined(lines);
  c.enabled = false;  // nothing opens: nothing to refuse
  EXPECT_TRUE(problems(c).empty());
}

TEST(ConfigValidate, NetworkNamesEveryBadKey) {
  network::NetworkConfig c;
  c.headset_address = "headset.local";
  c.node_address = "10.0.0.300";
  c.clock_port = c.node_video_port + 1;  // the node's RTCP port
  auto lines = problems(c);
  ASSERT_EQ(lines.size(), 3u) << joined(lines);
  EXPECT_TRUE(names(lines, "network.headset_address = 'headset.local'"));
  EXPECT_TRUE(names(lines, "network.node_address = '10.0.0.300'"));
  EXPECT_TRUE(names(lines, "network.clock_port: 5611 is also network.node_video_port + 1"))
      << joined(lines);
  // One address for both sides (loopback): the headset's and the node's ports must differ too.
  c = {};
  c.clock_port = c.node_video_port + 1;
  c.video_port = c.node_video_port;
  lines = problems(c);
  ASSERT_EQ(lines.size(), 3u) << joined(lines);  // RTP and RTCP clash, and the clock
  EXPECT_TRUE(names(lines, "network.node_video_port")) << joined(lines);
  EXPECT_TRUE(names(lines, "network.clock_port")) << joined(lines);
  c = {};
  c.video_port = c.node_video_port = c.clock_port = 0;  // free ports never clash
  EXPECT_TRUE(problems(c).empty()) << joined(problems(c));
  // Intra refresh is x264's: "auto" might pick a hardware encoder without it.
  c.h264_recovery = network::H264Recovery::kIntraRefresh;
  lines = problems(c);
  ASSERT_EQ(lines.size(), 1u) << joined(lines);
  EXPECT_TRUE(names(lines, "network.h264_encoder")) << joined(lines);
  EXPECT_NE(lines[0].find("intra-refresh"), std::string::npos) << lines[0];
  c.h264_encoder = network::H264Encoder::kX264;
  EXPECT_TRUE(problems(c).empty()) << joined(problems(c));
  c.video_codec = network::VideoCodec::kJpeg;  // no h264: nothing to refuse
  c.h264_encoder = network::H264Encoder::kAuto;
  EXPECT_TRUE(problems(c).empty()) << joined(problems(c));
}

TEST(ConfigValidate, FecPercentOutOfRangeIsRefusedNamingTheKey) {
  for (const char* bad : {"network.fec_percent=101", "network.fec_percent=-1"}) {
    auto r = app::loadAppConfig(std::nullopt, {bad});
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("network.fec_percent"), std::string::npos)
        << r.error().message;
  }
  auto ok = app::loadAppConfig(std::nullopt, {"network.fec_percent=25"});
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->config.network.fec_percent, 25);
}

TEST(ConfigValidate, RetransmissionKeysOutOfRangeAreRefusedNamingTheKey) {
  for (const char* bad :
       {"network.rtx_history_ms=5", "network.rtx_history_ms=20000", "network.rtx_wait_ms=0",
        "network.rtx_wait_ms=5000", "network.retransmission=3"}) {
    auto r = app::loadAppConfig(std::nullopt, {bad});
    ASSERT_FALSE(r.ok()) << bad;
    const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
    EXPECT_NE(r.error().message.find(key), std::string::npos) << r.error().message;
  }
  auto ok =
      app::loadAppConfig(std::nullopt, {"network.retransmission=false", "network.rtx_wait_ms=150"});
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_FALSE(ok->config.network.retransmission);
  EXPECT_EQ(ok->config.network.rtx_wait_ms, 150);
}

// The node must keep a packet as long as the headset may ask for it; only where RTX is used.
TEST(ConfigValidate, RtxHistoryShorterThanTheHeadsetsWaitIsRefused) {
  network::NetworkConfig c;
  c.rtx_history_ms = 100;
  c.rtx_wait_ms = 250;
  auto lines = problems(c);
  ASSERT_EQ(lines.size(), 1u) << joined(lines);
  EXPECT_TRUE(names(lines, "network.rtx_history_ms")) << joined(lines);
  EXPECT_NE(lines[0].find("100"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("(250 ms"), std::string::npos) << lines[0];
  // A jitter buffer longer than the resend wait is the headset's wait then.
  c.rtx_wait_ms = 50;
  c.jitter_buffer_ms = 300;
  lines = problems(c);
  ASSERT_EQ(lines.size(), 1u) << joined(lines);
  EXPECT_NE(lines[0].find("(300 ms"), std::string::npos) << lines[0];
  c.retransmission = false;  // no resends: nothing to keep
  EXPECT_TRUE(problems(c).empty()) << joined(problems(c));
  c.retransmission = true;
  c.video_codec = network::VideoCodec::kRaw;  // raw video is never resent
  EXPECT_TRUE(problems(c).empty()) << joined(problems(c));
}

// The binders' problems and the cross-field ones of several parts, in one error.
TEST(ConfigValidate, LoadReportsBinderAndCrossFieldProblemsTogether) {
  auto r = app::loadAppConfig(
      std::nullopt, {"robot.mode=rapid", "run.engage_at_start=true", "pose.source=openxr",
                     "camera.width_px=1281", "audio.gain_db=99", "safety.max_speed_mm_s=0"});
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  for (const char* key : {"run.engage_at_start", "pose.source", "camera.width_px",
                          "audio.gain_db = 99", "safety.max_speed_mm_s = 0"})
    EXPECT_NE(m.find(std::string("\n  ") + key), std::string::npos) << key << " in\n" << m;
  EXPECT_EQ(m.rfind("invalid configuration:", 0), 0u) << m;
}

// The home camera pose must lie inside [safety]'s box: a rule between [mapping] and [safety].
TEST(ConfigValidate, HomePoseOutsideTheSafetyBoxIsRefused) {
  app::AppConfig c;
  c.safety.workspace_max_mm[2] = 700;
  auto st = app::validateAppConfig(c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("mapping.home_joints_deg: safety: the start camera pose"),
            std::string::npos)
      << st.error().message;
}

// A configuration with three cross-field errors: `periscope run` prints all three and starts
// nothing (no run folder, no robot link, no display), with the usage exit code.
TEST(ConfigCli, ThreeCrossFieldErrorsArePrintedAndNothingStarts) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_config_cli_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto file = dir / "bad.toml";
  {
    std::ofstream(file)
        << "[pose]\nsource = \"log\"\n"
           "[robot]\nreconnect_backoff_min_ms = 900\nreconnect_backoff_max_ms = 90\n"
           "[safety]\nworkspace_min_mm = [150, 500, 250]\n";
  }
  const auto r = test::runCommand("cd '" + dir.string() + "' && " + PERISCOPE_EXE +
                                  " --config bad.toml run --headless --no-audio --seconds 30");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  for (const char* key :
       {"pose.log_file", "robot.reconnect_backoff_min_ms", "safety.workspace_min_mm"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in\n" << r.out;
  EXPECT_NE(r.out.find("bad.toml"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "runs")) << "a run folder was created";
  EXPECT_EQ(r.out.find("display:"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("robot link"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

// run.camera is gone: camera.source alone names the camera. An old configuration that still
// sets it, in a file or with --set, fails and says what to write instead.
TEST(ConfigRetired, RunCameraIsRefusedNamingCameraSource) {
  const auto file = test::tempFile("old_run_camera.toml");
  { std::ofstream(file) << "[run]\ncamera = \"virtual\"\n"; }
  auto loaded = app::loadAppConfig(file, {});
  std::filesystem::remove(file);
  ASSERT_FALSE(loaded.ok());
  const std::string& m = loaded.error().message;
  EXPECT_NE(m.find("run.camera = 'virtual': removed"), std::string::npos) << m;
  EXPECT_NE(m.find("write camera.source = \"virtual\""), std::string::npos) << m;
  EXPECT_NE(m.find(file.string()), std::string::npos) << "the file is named: " << m;
  EXPECT_EQ(m.find("unknown key"), std::string::npos) << m;
  auto source = app::loadAppConfig(
      std::nullopt, {"run.camera=source", "camera.source=file", "camera.file.path=rec.mkv"});
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.error().message.find("run.camera = 'source': removed"), std::string::npos)
      << source.error().message;
  EXPECT_NE(source.error().message.find("drop the key (camera.source already names the source)"),
            std::string::npos)
      << source.error().message;
  // The key is in neither the example nor the effective configuration.
  EXPECT_EQ(app::exampleConfigToml().find("\ncamera = "), std::string::npos);
  auto defaults = app::loadAppConfig(std::nullopt, {});
  ASSERT_TRUE(defaults.ok()) << defaults.error().message;
  EXPECT_EQ(defaults->effective.at_path("run.camera").node(), nullptr);
  // From the command line: a usage error before anything starts.
  auto cli = test::runPeriscope("--set run.camera=virtual run --headless --seconds 1");
  EXPECT_EQ(cli.exit_code, 2) << cli.out;
  EXPECT_NE(cli.out.find("camera.source"), std::string::npos) << cli.out;
  EXPECT_EQ(cli.out.find("display:"), std::string::npos) << "nothing ran: " << cli.out;
}

// Command-line shorthands take the config's spellings and refuse others with the allowed list.
TEST(ConfigCli, ModeFlagsRejectBadValuesWithTheAllowedList) {
  auto robot = test::runPeriscope("run --robot ufo");
  EXPECT_EQ(robot.exit_code, 2) << robot.out;
  EXPECT_NE(robot.out.find("sim,rapid,egm"), std::string::npos) << robot.out;
  auto camera = test::runPeriscope("run --camera webcam");
  EXPECT_EQ(camera.exit_code, 2) << camera.out;
  EXPECT_NE(camera.out.find("virtual,uvc,pair,file,synthetic,network"), std::string::npos)
      << camera.out;
  auto pose = test::runPeriscope("run --pose kinect");
  EXPECT_EQ(pose.exit_code, 2) << pose.out;
  EXPECT_NE(pose.out.find("openhmd,log,synthetic,openxr"), std::string::npos) << pose.out;
  auto node = test::runPeriscope("robot-node --camera webcam");
  EXPECT_EQ(node.exit_code, 2) << node.out;
  EXPECT_NE(node.out.find("virtual,uvc,pair,file,synthetic}"), std::string::npos) << node.out;
}

}  // namespace
}  // namespace periscope
