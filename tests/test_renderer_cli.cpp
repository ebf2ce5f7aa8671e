// tests/test_renderer_cli.cpp — `periscope render` end to end: GPU and CPU reference agree,
// compare exits non-zero below the threshold, --camera loads a calibration, bad input names the
// file and frame, hostile patterns are refused rather than formatted, and --telemetry writes
// frames.csv with the run loop's columns.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "capture/calibration_file.h"
#include "core/camera_model.h"
#include "core/frames_csv.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

using periscope::test::runPeriscope;

// The header both frames.csv writers produce (core/frames_csv.h).
std::string framesCsvHeader() {
  std::string header;
  for (const std::string_view c : periscope::core::kFramesCsvColumns)
    header += (header.empty() ? "" : ",") + std::string(c);
  return header;
}

class RenderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = periscope::test::freshTempDir(
        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "in");
    // Three 1280x480 side-by-side frames (the default camera model's size): a moving grid.
    for (int i = 0; i < 3; ++i) {
      cv::Mat m(480, 1280, CV_8UC3, cv::Scalar(40, 90, 140));
      for (int x = (i * 7) % 40; x < 1280; x += 40)
        cv::line(m, {x, 0}, {x, 479}, cv::Scalar(250, 250, 250), 3);
      for (int y = 0; y < 480; y += 40) cv::line(m, {0, y}, {1279, y}, cv::Scalar(20, 200, 60), 3);
      cv::circle(m, {320, 240}, 60, cv::Scalar(0, 0, 255), -1);
      cv::circle(m, {960, 240}, 60, cv::Scalar(255, 0, 0), -1);
      char name[32];
      std::snprintf(name, sizeof name, "%04d.png", i);
      cv::imwrite((dir_ / "in" / name).string(), m);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& rel) const { return (dir_ / rel).string(); }
  fs::path dir_;
};

TEST_F(RenderCli, GpuMatchesReferenceAndReportsTiming) {
  const std::string common = "render --input " + path("in/%04d.png") +
                             " --hmd dk2 --display-size 480x270 --rotation 5,-3,2";
  auto ref = runPeriscope(common + " --reference --out " + path("ref"));
  ASSERT_EQ(ref.exit_code, 0) << ref.out;
  EXPECT_NE(ref.out.find("rendered 3 frames 480x270"), std::string::npos) << ref.out;
  ASSERT_TRUE(fs::exists(path("ref/frame_0002.png")));
  auto gpu = runPeriscope(common + " --out " + path("gpu") + " --compare " + path("ref") +
                          " --min-psnr 40 --telemetry " + path("tel"));
  ASSERT_EQ(gpu.exit_code, 0) << gpu.out;
  EXPECT_NE(gpu.out.find("frame 2 psnr_db"), std::string::npos) << gpu.out;
  EXPECT_NE(gpu.out.find("frames/s"), std::string::npos) << gpu.out;
  EXPECT_NE(gpu.out.find("GPU ms/frame "), std::string::npos) << gpu.out;
  EXPECT_EQ(gpu.out.find("unavailable"), std::string::npos) << gpu.out;
  std::ifstream csv(path("tel/frames.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, framesCsvHeader()) << "render and run write one frames.csv schema";
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 3);
}

// --input is the only pattern a user gives; it is parsed (one %d, width at most 20), never
// handed to printf. --out is a folder or video name taken literally.
TEST_F(RenderCli, HostileFramePatternsAreRefusedNotFormatted) {
  for (const std::string pattern : {"%s%s%n", "%999999d", "%d%n", "%n", "%.9999f", "%08x%d"}) {
    const auto r = runPeriscope("render --reference --input '" + path("in/" + pattern + ".png") +
                                "' --display-size 64x36");
    EXPECT_EQ(r.exit_code, 1) << pattern << "\n" << r.out;
    EXPECT_NE(r.out.find("frame pattern"), std::string::npos) << pattern << "\n" << r.out;
    EXPECT_LT(r.out.size(), 4000u) << pattern << ": the error names the pattern, not an expansion";
  }
  const std::string out_dir = path("out%s%s%n%999999d");
  const auto r = runPeriscope("render --reference --input '" + path("in/%04d.png") +
                              "' --display-size 64x36 --frames 1 --out '" + out_dir + "'");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(fs::exists(fs::path(out_dir) / "frame_0000.png")) << r.out;
}

TEST_F(RenderCli, CompareBelowThresholdExitsNonZero) {
  const std::string common = "render --input " + path("in/%04d.png") + " --display-size 240x136";
  ASSERT_EQ(runPeriscope(common + " --hmd flat --out " + path("flat")).exit_code, 0);
  auto r = runPeriscope(common + " --hmd dk2 --compare " + path("flat") + " --min-psnr 40");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("BELOW"), std::string::npos) << r.out;
}

TEST_F(RenderCli, WritesAVideo) {
  auto r = runPeriscope("render --input " + path("in/%04d.png") + " --display-size 240x136 --out " +
                        path("out.avi"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_GT(fs::file_size(path("out.avi")), 1000u);
}

TEST_F(RenderCli, CameraCalibrationFileChangesTheOutput) {
  namespace capture = periscope::capture;
  namespace core = periscope::core;
  const core::StereoCalibration approximate = core::approximateOvrvisionCalibration();
  ASSERT_TRUE(capture::saveStereoCalibration(approximate, path("same.yaml")).ok());
  core::StereoCalibration wider = approximate;  // a shorter focal length: a wider view
  for (core::EyeCamera* eye : {&wider.left, &wider.right}) {
    eye->intrinsics.fx_px *= 0.8;
    eye->intrinsics.fy_px *= 0.8;
  }
  ASSERT_TRUE(capture::saveStereoCalibration(wider, path("wider.yaml")).ok());

  const std::string common =
      "render --input " + path("in/%04d.png") + " --hmd dk2 --display-size 240x136 --reference";
  ASSERT_EQ(runPeriscope(common + " --out " + path("default")).exit_code, 0);
  auto same = runPeriscope(common + " --camera " + path("same.yaml") + " --compare " +
                           path("default") + " --min-psnr 60");
  EXPECT_EQ(same.exit_code, 0) << "the saved default model renders like the built-in one\n"
                               << same.out;
  auto changed = runPeriscope(common + " --camera " + path("wider.yaml") + " --compare " +
                              path("default") + " --min-psnr 40");
  EXPECT_EQ(changed.exit_code, 3) << changed.out;
  EXPECT_NE(changed.out.find("BELOW"), std::string::npos) << changed.out;

  auto missing = runPeriscope(common + " --camera " + path("nothing.yaml"));
  EXPECT_EQ(missing.exit_code, 2) << "an unusable camera model is a setup error\n" << missing.out;
  EXPECT_NE(missing.out.find(path("nothing.yaml")), std::string::npos) << missing.out;
}

TEST_F(RenderCli, BadInputNamesTheFileAndFrame) {
  auto missing = runPeriscope("render --input " + path("nothing.png"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.out.find(path("nothing.png")), std::string::npos) << missing.out;

  std::ofstream(path("in/0003.png")) << "not a png";
  auto corrupt = runPeriscope("render --input " + path("in/%04d.png") + " --display-size 240x136");
  EXPECT_NE(corrupt.exit_code, 0);
  EXPECT_NE(corrupt.out.find("frame 3"), std::string::npos) << corrupt.out;
  EXPECT_NE(corrupt.out.find(path("in/0003.png")), std::string::npos) << corrupt.out;

  cv::imwrite(path("small.png"), cv::Mat(100, 200, CV_8UC3, cv::Scalar(1, 2, 3)));
  auto small = runPeriscope("render --input " + path("small.png"));
  EXPECT_NE(small.exit_code, 0);
  EXPECT_NE(small.out.find("200x100"), std::string::npos) << small.out;
  EXPECT_NE(small.out.find("1280x480"), std::string::npos) << small.out;

  fs::create_directories(dir_ / "mixed");
  fs::copy_file(dir_ / "in" / "0000.png", dir_ / "mixed" / "0000.png");
  cv::imwrite(path("mixed/0001.png"), cv::Mat(480, 640, CV_8UC3, cv::Scalar(9, 9, 9)));
  auto mixed = runPeriscope("render --input " + path("mixed/%04d.png") + " --display-size 240x136");
  EXPECT_NE(mixed.exit_code, 0);
  EXPECT_NE(mixed.out.find("frame 1 (" + path("mixed/0001.png") + "): 640x480"), std::string::npos)
      << mixed.out;

  auto rot = runPeriscope("render --input " + path("small.png") + " --rotation 5,x");
  EXPECT_EQ(rot.exit_code, 2);
  EXPECT_NE(rot.out.find("--rotation"), std::string::npos) << rot.out;
}

// Missing, non-video and truncated inputs end non-zero (no hang) naming the file and the
// reason, leave no empty output folder; an oversized image is refused from its header.
TEST_F(RenderCli, BrokenInputsFailFastAndLeaveNothingBehind) {
  {
    cv::VideoWriter w(path("whole.mkv"), cv::CAP_FFMPEG,
                      cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30, cv::Size(1280, 480), true);
    ASSERT_TRUE(w.isOpened());
    const cv::Mat frame = cv::imread(path("in/0000.png"));
    for (int i = 0; i < 60; ++i) w.write(frame);
  }
  {
    std::ifstream in(path("whole.mkv"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(path("cut.mkv"), std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 4));
  }
  std::ofstream(path("notes.mkv")) << "plain text\n";
  // A PNG header claiming 8000x8000 and nothing else: refusing it by name and size proves that
  // nothing was decoded.
  const unsigned char big[] = {0x89, 'P', 'N',  'G',  '\r', '\n', 0x1A, '\n', 0,    0,
                               0,    13,  'I',  'H',  'D',  'R',  0,    0,    0x1F, 0x40,
                               0,    0,   0x1F, 0x40, 8,    2,    0,    0,    0};
  std::ofstream(path("big.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(big), sizeof big);
  struct Case {
    std::string file, reason;
  };
  for (const Case& c :
       {Case{"absent.mkv", "does not exist"}, Case{"notes.mkv", "is not a video FFmpeg can read"},
        Case{"cut.mkv", "ended early at frame "},
        Case{"big.png", "8000x8000 is above the limit"}}) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = periscope::test::runCommand("timeout -s KILL 60 " + std::string(PERISCOPE_EXE) +
                                         " render --reference --display-size 64x36 --input " +
                                         path(c.file) + " --out " + path("out_" + c.file));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, 1) << c.file << "\n" << r.out;
    // A hang, not a speed: well under the KILL at 60 s on any load.
    EXPECT_LT(s, 30.0) << c.file;
    EXPECT_NE(r.out.find(c.file), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(c.reason), std::string::npos) << r.out;
    if (c.file != "cut.mkv") {
      EXPECT_FALSE(fs::exists(path("out_" + c.file))) << "no empty output folder: " << c.file;
    }
  }
  auto allowed = runPeriscope("render --reference --display-size 64x36 --allow-truncated --input " +
                              path("cut.mkv"));
  EXPECT_EQ(allowed.exit_code, 0) << allowed.out;
  EXPECT_NE(allowed.out.find("ended early"), std::string::npos) << "still said: " << allowed.out;
  EXPECT_NE(allowed.out.find("nothing will be written"), std::string::npos) << allowed.out;
  EXPECT_NE(runPeriscope("render --input " + path("cut.mkv") + " --frames -1").exit_code, 0);
  EXPECT_NE(runPeriscope("render --input " + path("cut.mkv") + " --min-psnr -5").exit_code, 0);
  EXPECT_NE(
      runPeriscope("render --input " + path("cut.mkv") + " --display-size 99999x10").exit_code, 0);
}

}  // namespace
