// tests/test_run_network.cpp — the two-machine setup in miniature, on loopback: `periscope
// robot-node` (virtual camera + embedded virtual controller) in a child process, `periscope run
// --camera network --robot rapid` in this one. The displayed image is read back and its frame
// code must name the capture telemetry says was shown (the end-to-end check, through the
// network), and the shared clock must be followed.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "capture/frame_code.h"
#include "loopback_ports.h"
#include "test_support.h"

namespace periscope::app::run {
namespace {

std::vector<std::string> networkKeys(int video_port, int node_port, int clock_port,
                                     const std::string& codec) {
  return {"network.headset_address=\"127.0.0.1\"", "network.node_address=\"127.0.0.1\"",
          "network.video_port=" + std::to_string(video_port),
          "network.node_video_port=" + std::to_string(node_port),
          "network.clock_port=" + std::to_string(clock_port),
          "network.video_codec=\"" + codec + "\"", "network.jitter_buffer_ms=20",
          // Video only: the microphone's default ports are fixed, and two of these tests may
          // run at once (ctest -j); the audio path has its own tests.
          "network.audio_codec=\"off\"",
          // The virtual camera at its default scale: 640x240 frames.
          "camera.width_px=640", "camera.height_px=240"};
}

// transport "srt": the passphrase comes from the environment (inherited by the node) and
// must appear in no output, log or file of the run.
void expectSimulatedCellOverTheNetwork(const std::string& codec,
                                       const std::string& transport = "rtp") {
  const std::string passphrase = "e2e-srt-passphrase-5b1d";
  std::ostringstream own_log;
  auto own_sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(own_log);
  if (transport == "srt") {
    ::setenv("PERISCOPE_SRT_PASSPHRASE", passphrase.c_str(), 1);
    spdlog::default_logger()->sinks().push_back(own_sink);
  }
  struct Cleanup {
    std::shared_ptr<spdlog::sinks::sink> sink;
    ~Cleanup() {
      ::unsetenv("PERISCOPE_SRT_PASSPHRASE");
      auto& sinks = spdlog::default_logger()->sinks();
      sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
    }
  } cleanup{own_sink};
  const int video = test::freeLoopbackPort(SOCK_DGRAM, true),
            node = test::freeLoopbackPort(SOCK_DGRAM, true),
            clock = test::freeLoopbackPort(SOCK_DGRAM), rapid = test::freeLoopbackPort(SOCK_STREAM);
  ASSERT_TRUE(video && node && clock && rapid);
  const auto dir = test::freshTempDir("run_network_" + codec + "_" + transport);
  auto keys = networkKeys(video, node, clock, codec);
  keys.push_back("network.transport=\"" + transport + "\"");
  std::string node_args =
      "robot-node --seconds 9 --camera virtual --set robot.rapid_port=" + std::to_string(rapid) +
      " --set run.virtual_camera_fps_hz=30";
  for (const auto& k : keys) node_args += " --set '" + k + "'";
  test::CliRun node_run;
  std::thread node_thread([&] { node_run = test::runPeriscope(node_args); });

  std::vector<std::string> o = {"display.mode=headless",
                                "display.window_width_px=640",
                                "display.window_height_px=360",
                                "audio.enabled=false",
                                "telemetry.directory=\"" + dir.string() + "\"",
                                "run.seconds=5",
                                "run.camera=\"source\"",
                                "camera.source=\"network\"",
                                "robot.mode=\"rapid\"",
                                "robot.address=\"127.0.0.1\"",
                                "robot.rapid_port=" + std::to_string(rapid)};
  o.insert(o.end(), keys.begin(), keys.end());
  // The node needs a moment to serve its controller and clock.
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  auto loaded = loadAppConfig(std::nullopt, o);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  RunHooks hooks;
  hooks.readback_every = 3;
  int decoded = 0, mismatches = 0;
  hooks.on_readback = [&](const renderer::RgbImage& img, const FrameRecord& rec) {
    if (rec.camera_seq_index < 0) return;
    capture::ImageView view{img.rgb.data(), img.width_px, img.height_px,
                            static_cast<std::size_t>(img.width_px) * 3, 3};
    for (const auto& found : capture::findFrameCodes(view)) {
      ++decoded;
      // Sent in the node's clock, shown in this one's: on loopback the offset is ~0 but not
      // exactly, so the match is within the clock's error (<= 1 ms) rather than exact.
      if (std::llabs(found.code.capture_ns - rec.capture_ns) > core::kNsPerMs) ++mismatches;
    }
  };
  auto summary = runPeriscope(loaded->config, hooks);
  node_thread.join();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(node_run.exit_code, 0) << node_run.out;
  EXPECT_GT(summary->camera_frames_shown, 10u) << summary->camera_status << "\n" << node_run.out;
  EXPECT_GT(decoded, 0) << "no frame code in any displayed image; " << summary->camera_status;
  EXPECT_EQ(mismatches, 0) << "the display showed a different capture than telemetry says";
  EXPECT_NE(summary->robot_status.find("connected"), std::string::npos) << summary->robot_status;
  // network.csv: the clock was followed and its offset is within 1 ms of the true zero.
  std::ifstream csv(dir / "network.csv");
  ASSERT_TRUE(csv) << "no network.csv";
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("time_ns,clock_synced_flag,clock_offset_ns", 0), 0u) << line;
  int synced_rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string t, synced, offset;
    std::getline(ss, t, ',');
    std::getline(ss, synced, ',');
    std::getline(ss, offset, ',');
    if (synced != "1") continue;
    ++synced_rows;
    EXPECT_LE(std::llabs(std::stoll(offset)), core::kNsPerMs) << line;
  }
  EXPECT_GT(synced_rows, 10);
  if (transport != "srt") return;
  EXPECT_NE(summary->camera_status.find("SRT"), std::string::npos) << summary->camera_status;
  // The passphrase: in no output of either side, no log line, no file of the run folder, and
  // not in `periscope config` (the effective configuration) with it in the environment.
  EXPECT_EQ(node_run.out.find(passphrase), std::string::npos) << "the node printed it";
  EXPECT_FALSE(own_log.str().empty()) << "the headset's log was not captured";
  EXPECT_EQ(own_log.str().find(passphrase), std::string::npos) << "the headset logged it";
  EXPECT_EQ(summary->camera_status.find(passphrase), std::string::npos);
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    ++files;
    std::ifstream f(e.path(), std::ios::binary);
    const std::string content((std::istreambuf_iterator<char>(f)), {});
    EXPECT_EQ(content.find(passphrase), std::string::npos) << e.path() << " holds it";
  }
  EXPECT_GT(files, 2);
  std::string config_args = "config --set 'network.srt_passphrase=\"" + passphrase + "\"'";
  for (const auto& k : keys) config_args += " --set '" + k + "'";
  const auto config = test::runPeriscope(config_args);
  EXPECT_EQ(config.exit_code, 0) << config.out;
  EXPECT_NE(config.out.find("srt_passphrase"), std::string::npos) << config.out;
  EXPECT_EQ(config.out.find(passphrase), std::string::npos) << config.out;
}

TEST(RunNetwork, SimulatedCellOverTheNetworkJpeg) {
  expectSimulatedCellOverTheNetwork("jpeg");
}

TEST(RunNetwork, SimulatedCellOverTheNetworkH264) {
  expectSimulatedCellOverTheNetwork("h264");
}

TEST(RunNetwork, SimulatedCellOverSrtKeepsThePassphraseSecret) {
  expectSimulatedCellOverTheNetwork("h264", "srt");
}

}  // namespace
}  // namespace periscope::app::run
