// tests/test_capture_cli.cpp — `periscope record` and `periscope calibrate` as a user runs
// them: Ctrl-C finishes a playable recording; bad input gives a clear error and exit code.
#include <gtest/gtest.h>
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
#include <thread>

#include "capture/calibration_file.h"
#include "capture/file_source.h"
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

TEST(RecordCommand, CtrlCFinishesAPlayableRecording) {
  const auto dir = tempDir("record");
  const auto out = dir / "rec.mkv";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string exe = PERISCOPE_EXE;
    execl(exe.c_str(), exe.c_str(), "--log-level", "warn", "--set", "camera.width_px=480", "--set",
          "camera.height_px=140", "--set", "camera.synthetic.code_cell_px=6", "record", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait (generously: shared machine) until frames are being written, then Ctrl-C.
  const auto csv = defaultTimestampsPath(out);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < end && lineCount(csv) < 6)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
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
      "--set camera.width_px=480 --set camera.height_px=140 --set camera.synthetic.code_cell_px=6 "
      "record " +
      (dir / "frames").string() + " --frames 4");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("recorded 4 frames"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_000003.png"));
  EXPECT_EQ(lineCount(dir / "frames" / "timestamps.csv"), 5u);
  auto bad = runPeriscope("record " + (dir / "x.avi").string() + " --frames 1");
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

}  // namespace
}  // namespace periscope::capture
