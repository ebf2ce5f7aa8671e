// tests/test_capture_cli.cpp — `periscope record` and `periscope calibrate` as a user runs
// them: Ctrl-C finishes a playable recording; bad input gives a clear error and exit code.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core/persistence.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "capture/calibration_file.h"
#include "capture/file_source.h"
#include "loopback_ports.h"
#include "test_support.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

using test::runPeriscope;

fs::path tempDir(const std::string& name) {
  return test::freshTempDir(name);
}

std::size_t lineCount(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// Starts `periscope record OUT` on a small synthetic source in a child process and waits
// (generously: shared machine) until its timestamps CSV has `lines` lines; the child's pid, or
// -1 if fork failed.
pid_t startRecording(const fs::path& out, std::size_t lines) {
  const pid_t pid = fork();
  if (pid < 0) return pid;
  if (pid == 0) {
    const std::string exe = PERISCOPE_EXE;
    execl(exe.c_str(), exe.c_str(), "--log-level", "warn", "--set", "camera.source=synthetic",
          "--set", "camera.width_px=480", "--set", "camera.height_px=140", "--set",
          "camera.synthetic.code_cell_px=6", "record", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto csv = defaultTimestampsPath(out);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < end && lineCount(csv) < lines)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return pid;
}

TEST(RecordCommand, CtrlCFinishesAPlayableRecording) {
  const auto dir = tempDir("record");
  const auto out = dir / "rec.mkv";
  const pid_t pid = startRecording(out, 6);
  ASSERT_GE(pid, 0);
  const auto csv = defaultTimestampsPath(out);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::size_t rows = lineCount(csv) - 1;  // minus the header
  EXPECT_GE(rows, 5u);
  cv::VideoCapture cap(out.string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened()) << "the finished file opens";
  cv::Mat frame;
  std::size_t frames = 0;
  int width_px = 0;
  while (cap.read(frame)) {
    width_px = frame.cols;
    ++frames;
  }
  EXPECT_EQ(frames, rows) << "every frame in the CSV is in the file";
  EXPECT_EQ(width_px, 480);
}

TEST(RecordCommand, FrameLimitAndBadOutput) {
  const auto dir = tempDir("limit");
  auto r = runPeriscope(
      "--set camera.source=synthetic --set camera.width_px=480 --set camera.height_px=140 --set "
      "camera.synthetic.code_cell_px=6 record " +
      (dir / "frames").string() + " --frames 4");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("recorded 4 frames"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_000003.png"));
  EXPECT_EQ(lineCount(dir / "frames" / "timestamps.csv"), 5u);
  auto bad = runPeriscope("--set camera.source=synthetic record " + (dir / "x.avi").string() +
                          " --frames 1");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("use a .mkv file"), std::string::npos) << bad.out;
  auto nofile = runPeriscope("--set camera.source=file record " + (dir / "y.mkv").string());
  EXPECT_EQ(nofile.exit_code, 2);
  EXPECT_NE(nofile.out.find("camera.file.path"), std::string::npos) << nofile.out;
}

TEST(CalibrateCommand, ImportsOvrvisionAndRejectsABoardlessRecording) {
  const auto dir = tempDir("calibrate");
  const auto xml = dir / "ovrvisionpro_conf.xml";
  {
    cv::FileStorage fs(xml.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_XML);
    fs << "LeftCameraInstric" << (cv::Mat_<double>(3, 3) << 900, 0, 640, 0, 900, 480, 0, 0, 1);
    fs << "RightCameraInstric" << (cv::Mat_<double>(3, 3) << 900, 0, 640, 0, 900, 480, 0, 0, 1);
    fs << "LeftCameraDistortion" << cv::Mat::zeros(1, 8, CV_64F) << "RightCameraDistortion"
       << cv::Mat::zeros(1, 8, CV_64F);
    fs << "R1" << cv::Mat::eye(3, 3, CV_64F) << "R2" << cv::Mat::eye(3, 3, CV_64F);
    fs << "T" << (cv::Mat_<double>(1, 3) << -61, 0, 0);
  }
  const auto yaml = dir / "calibration.yaml";
  auto r = runPeriscope("calibrate --import-ovrvision " + xml.string() + " -o " + yaml.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto c = loadStereoCalibration(yaml);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->left.intrinsics.fx_px, 450);  // 640-wide eyes of the default 1280x480

  // A recording with no board: every view is rejected with a reason, and the command fails.
  const auto rec = dir / "plain.mkv";
  {
    cv::VideoWriter w(rec.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30,
                      cv::Size(320, 120), true);
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(120, 320, CV_8UC3, cv::Scalar::all(40 * i)));
  }
  auto none =
      runPeriscope("calibrate --input " + rec.string() + " -o " + (dir / "none.yaml").string());
  EXPECT_EQ(none.exit_code, 3) << none.out;
  EXPECT_NE(none.out.find("rejected: left: board not found"), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(dir / "none.yaml"));
}

const std::string kSmallSynthetic =
    "--set camera.source=synthetic --set camera.width_px=480 --set camera.height_px=140 --set "
    "camera.synthetic.code_cell_px=6 ";

// Capture times of a recording's CSV.
std::vector<long long> captureTimes(const fs::path& rec) {
  std::ifstream in(defaultTimestampsPath(rec));
  std::string line;
  std::getline(in, line);
  std::vector<long long> out;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (int i = 0; i < 3; ++i) std::getline(row, cell, ',');
    out.push_back(std::stoll(cell));
  }
  return out;
}

std::size_t decodable(const fs::path& rec) {
  cv::VideoCapture cap(rec.string(), cv::CAP_FFMPEG);
  std::size_t n = 0;
  for (cv::Mat m; cap.read(m) && !m.empty();) ++n;
  return n;
}

// Missing, non-video and truncated inputs: record and calibrate exit non-zero on the error
// itself (before the 10 s no-signal give-up) with a message naming the file and the reason, and
// no crash.
TEST(RecordCommand, BadInputsEndOnTheErrorNamingTheFileAndTheReason) {
  const auto dir = tempDir("bad_inputs");
  ASSERT_EQ(runPeriscope("--set camera.source=synthetic --set camera.width_px=160 --set "
                         "camera.height_px=60 --set camera.synthetic.frame_code=false --set "
                         "camera.fps_hz=100 record " +
                         (dir / "whole.mkv").string() + " --frames 30")
                .exit_code,
            0);
  {
    std::ifstream in(dir / "whole.mkv", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "cut.mkv", std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 3));
  }
  std::ofstream(dir / "notes.mkv") << "this is text, not a video\n";
  struct Case {
    std::string file, reason;
  };
  for (const Case& c :
       {Case{"absent.mkv", "does not exist"}, Case{"notes.mkv", "is not a video FFmpeg can read"},
        Case{"cut.mkv", "ended early at frame "}}) {
    const std::string in = (dir / c.file).string();
    for (const std::string& args :
         {"record " + (dir / ("copy_" + c.file)).string() + " --input " + in,
          "--set camera.source=file --set camera.file.loop=false --set camera.file.path=" + in +
              " record " + (dir / ("cfg_" + c.file)).string(),
          "calibrate --input " + in + " -o " + (dir / "c.yaml").string()}) {
      const auto t0 = std::chrono::steady_clock::now();
      auto r = test::runCommand("timeout -s KILL 60 " + std::string(PERISCOPE_EXE) + " " + args);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_GT(r.exit_code, 0) << args << "\n" << r.out;  // -1: killed or crashed
      // Below record's 10 s no-signal give-up: the bad input ended it, not the silence after.
      // (Not a speed figure: a loaded machine may take seconds to start the binary.)
      EXPECT_LT(s, 9.0) << args;
      EXPECT_NE(r.out.find(c.file), std::string::npos) << r.out;
      EXPECT_NE(r.out.find(c.reason), std::string::npos) << args << "\n" << r.out;
    }
  }
  EXPECT_FALSE(fs::exists(dir / "copy_absent.mkv"))
      << "a recording that got nothing leaves nothing";
  EXPECT_FALSE(fs::exists(defaultTimestampsPath(dir / "copy_absent.mkv")));
  EXPECT_FALSE(fs::exists(dir / "c.yaml"));
  // A looping source that never gets a signal: record gives up after --no-signal-timeout-s.
  auto r = runPeriscope(
      "--set camera.source=file --set camera.file.path=" + (dir / "absent.mkv").string() +
      " record " + (dir / "x.mkv").string() + " --no-signal-timeout-s 1");
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_NE(r.out.find("no signal from file"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
  EXPECT_NE(runPeriscope("record " + (dir / "y.mkv").string() + " --frames -1").exit_code, 0);
}

// Copying a 30 fps recording keeps its capture times and its frame rate.
TEST(RecordCommand, ACopyOfARecordingKeepsItsTimingAndRate) {
  const auto dir = tempDir("copy");
  const auto orig = dir / "orig.mkv";
  auto r = runPeriscope(kSmallSynthetic + "--set camera.fps_hz=30 record " + orig.string() +
                        " --frames 20");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const std::string& args :
       {"record " + (dir / "copy.mkv").string() + " --input " + orig.string(),
        "--set camera.source=file --set camera.file.pacing=consumer --set camera.file.loop=false "
        "--set camera.file.path=" +
            orig.string() + " record " + (dir / "copy_cfg").string()}) {
    auto c = runPeriscope(args);
    ASSERT_EQ(c.exit_code, 0) << c.out;
  }
  const auto a = captureTimes(orig);
  ASSERT_EQ(a.size(), 20u);
  for (const fs::path& copy : {dir / "copy.mkv", dir / "copy_cfg"}) {
    const auto b = captureTimes(copy);
    ASSERT_EQ(b.size(), a.size()) << copy;
    for (std::size_t i = 1; i < a.size(); ++i)
      EXPECT_NEAR(static_cast<double>((b[i] - b[i - 1]) - (a[i] - a[i - 1])), 0, 1e6)
          << copy << " frame " << i;
    EXPECT_EQ(b.front(), a.front()) << "the original capture times themselves";
  }
  cv::VideoCapture cap((dir / "copy.mkv").string(), cv::CAP_FFMPEG);
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 30, 1e-6) << "the source's rate, not camera.fps_hz";
  // A copy of the copy: still the original times.
  ASSERT_EQ(runPeriscope("record " + (dir / "copy2.mkv").string() + " --input " +
                         (dir / "copy.mkv").string())
                .exit_code,
            0);
  EXPECT_EQ(captureTimes(dir / "copy2.mkv"), a);
}

// SIGKILL mid-recording: the file plays, its CSV covers all but the last few decodable frames,
// and the file source replays them with their capture times.
TEST(RecordCommand, AKilledRecordingReplaysWithItsCaptureTimes) {
  const auto dir = tempDir("killed");
  const auto out = dir / "killed.mkv";
  const pid_t pid = startRecording(out, 30);
  ASSERT_GE(pid, 0);
  const auto csv = defaultTimestampsPath(out);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t frames = decodable(out);
  const auto times = captureTimes(out);
  ASSERT_GE(frames, 25u);
  EXPECT_GE(times.size() + 3, frames) << "the CSV covers all but the last few frames";
  // Replay: every decodable frame, the first ones with their recorded times.
  const auto copy = dir / "replayed.mkv";
  auto r = runPeriscope("record " + copy.string() + " --input " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto replayed = captureTimes(copy);
  EXPECT_GE(replayed.size() + 3, frames) << r.out;
  for (std::size_t i = 0; i < std::min(times.size(), replayed.size()); ++i)
    EXPECT_EQ(replayed[i], times[i]) << "frame " << i;
}

// A full disk (tmpfs) and a file size limit (RLIMIT_FSIZE): the command says how many frames are
// safely on disk, and exactly that many decode.
TEST(RecordCommand, AFailedWriteReportsExactlyTheFramesThatDecode) {
  const auto dir = tempDir("full");
  const auto mnt = dir / "mnt";
  fs::create_directories(mnt);
  std::vector<std::pair<std::string, fs::path>> runs;
  const bool mounted = ::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") == 0;
  if (mounted)
    runs.push_back({std::string(PERISCOPE_EXE) + " " + kSmallSynthetic +
                        "--set camera.fps_hz=200 record " + (mnt / "full.mkv").string(),
                    mnt / "full.mkv"});
  // 512 blocks of 1 KiB; SIGXFSZ ignored so the write fails with EFBIG.
  runs.push_back({"sh -c 'ulimit -f 512; trap \"\" XFSZ; exec " + std::string(PERISCOPE_EXE) + " " +
                      kSmallSynthetic + "--set camera.fps_hz=200 record " +
                      (dir / "limited.mkv").string() + "'",
                  dir / "limited.mkv"});
  for (const auto& [command, file] : runs) {
    auto r = test::runCommand("timeout -s KILL 120 " + command);
    EXPECT_EQ(r.exit_code, 1) << r.out;
    const auto at = r.out.find(" frames are safely in ");
    ASSERT_NE(at, std::string::npos) << r.out;
    const auto start = r.out.rfind(' ', at - 1) + 1;
    const std::size_t reported = std::stoul(r.out.substr(start, at - start));
    EXPECT_GT(reported, 0u);
    EXPECT_EQ(decodable(file), reported) << r.out;
    EXPECT_EQ(captureTimes(file).size(), reported);
    EXPECT_NE(r.out.find("recorded " + std::to_string(reported) + " frames"), std::string::npos)
        << "the summary counts only frames written: " << r.out;
  }
  if (mounted) ::umount(mnt.c_str());
}

// record and calibrate open their camera through the same registry as run and robot-node:
// every camera.source name reaches it, and one that makes no sense for the command is refused
// with the reason, as a usage error, before any output exists.
TEST(RecordCommand, EveryCameraSourceGoesThroughTheRegistry) {
  const auto dir = tempDir("registry");
  auto virt = runPeriscope("--set camera.source=virtual record " + (dir / "v.mkv").string() +
                           " --frames 1");
  EXPECT_EQ(virt.exit_code, 2) << virt.out;
  EXPECT_NE(virt.out.find("`periscope record` drives no arm"), std::string::npos) << virt.out;
  EXPECT_FALSE(fs::exists(dir / "v.mkv"));
  auto board =
      runPeriscope("--set camera.source=virtual calibrate -o " + (dir / "v.yaml").string());
  EXPECT_EQ(board.exit_code, 2) << board.out;
  EXPECT_NE(board.out.find("no chessboard"), std::string::npos) << board.out;
  EXPECT_FALSE(fs::exists(dir / "v.yaml"));
  // The default camera is the simulated cell's: record says what to choose instead.
  auto by_default = runPeriscope("record " + (dir / "d.mkv").string() + " --frames 1");
  EXPECT_EQ(by_default.exit_code, 2) << by_default.out;
  EXPECT_NE(by_default.out.find("name another source (uvc, pair, file, synthetic, network)"),
            std::string::npos)
      << by_default.out;

  // The robot node's stream, with no node there: record waits for it, then gives up.
  test::LoopbackPortSet ports;
  const int node_video = ports.take(SOCK_DGRAM, true), clock = ports.take(SOCK_DGRAM);
  ASSERT_TRUE(node_video && clock) << "no free loopback port";
  ports.release();
  const std::string network =
      "--set camera.source=network --set network.video_port=0 --set "
      "network.node_video_port=" +
      std::to_string(node_video) + " --set network.clock_port=" + std::to_string(clock) + " ";
  auto stream =
      runPeriscope(network + "record " + (dir / "n.mkv").string() + " --no-signal-timeout-s 1");
  EXPECT_EQ(stream.exit_code, 4) << stream.out;
  EXPECT_NE(stream.out.find("no signal from network"), std::string::npos) << stream.out;
  EXPECT_NE(stream.out.find("waiting for the node's clock and first frame"), std::string::npos)
      << stream.out;
  // A bad network value is a configuration error naming its key, before anything binds.
  auto bad = runPeriscope(network + "--set network.node_address=robot.local record " +
                          (dir / "b.mkv").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("network.node_address"), std::string::npos) << bad.out;
}

}  // namespace
}  // namespace periscope::capture
