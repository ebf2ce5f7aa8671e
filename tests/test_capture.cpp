// tests/test_capture.cpp — capture: frame code, sources (synthetic, file, uvc, pair),
// YUYV conversion, recording and calibration files.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "capture/file_source.h"
#include "capture/frame_code.h"
#include "capture/media_input.h"
#include "capture/open_source.h"
#include "capture/pair/pair_source.h"
#include "capture/recorder.h"
#include "capture/src/yuyv.h"
#include "capture/synthetic/synthetic_source.h"
#include "capture/uvc/uvc_source.h"
#include "test_support.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  return test::freshTempDir(name);
}

template <class Pred>
bool eventually(Pred pred) {
  return test::waitUntil(pred);
}

SyntheticOptions smallPattern() {
  SyntheticOptions o;
  o.width_px = 640;
  o.height_px = 240;
  o.fps_hz = 200;
  o.code_layout.cell_px = 8;
  return o;
}

cv::Mat asMat(const core::StereoFrame& f) {
  return cv::Mat(f.height_px, f.width_px, CV_8UC3, const_cast<std::uint8_t*>(f.pixels.data()));
}

TEST(FrameCode, RoundTripsInBothEyes) {
  core::StereoFrame f;
  const FrameCode code{1'234'567'890'123'456'789LL, 4'000'000'123u};
  drawSyntheticFrame(f, smallPattern(), 7, 0);
  ASSERT_TRUE(drawFrameCode(f, code, smallPattern().code_layout).ok());
  const auto found = findFrameCodes(viewOf(f));
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].code, code);
  EXPECT_EQ(found[1].code, code);
  EXPECT_NEAR(found[0].center_x_px, 160, 4);
  EXPECT_NEAR(found[1].center_x_px, 480, 4);
  EXPECT_NEAR(found[0].center_y_px, 120, 4);
}

TEST(FrameCode, EveryPixelFormatDecodes) {
  for (auto fmt : {core::PixelFormat::kRgb8, core::PixelFormat::kBgra8, core::PixelFormat::kGray8,
                   core::PixelFormat::kYuyv}) {
    SyntheticOptions o = smallPattern();
    o.format = fmt;
    core::StereoFrame f;
    drawSyntheticFrame(f, o, 99, 5'000'000'000LL);
    const auto found = findFrameCodes(viewOf(f));
    ASSERT_EQ(found.size(), 2u) << core::pixelFormatName(fmt);
    EXPECT_EQ(found[0].code, (FrameCode{5'000'000'000LL, 99})) << core::pixelFormatName(fmt);
  }
}

TEST(FrameCode, SurvivesResizeBlurAndBarrelWarp) {
  core::StereoFrame f;
  const FrameCode code{987'654'321'000LL, 31337};
  drawSyntheticFrame(f, smallPattern(), 31337, code.capture_ns);
  const cv::Mat src = asMat(f);
  const auto decodeMat = [](const cv::Mat& m) {
    ImageView v{m.data, m.cols, m.rows, m.step, static_cast<int>(m.elemSize())};
    return findFrameCodes(v);
  };
  for (double scale : {0.8, 1.0, 1.37}) {
    cv::Mat scaled;
    cv::resize(src, scaled, {}, scale, scale * 1.05, cv::INTER_LINEAR);
    const auto found = decodeMat(scaled);
    ASSERT_EQ(found.size(), 2u) << "scale " << scale;
    EXPECT_EQ(found[1].code, code);
  }
  // Barrel distortion of one eye, like a lens pre-distortion, then blur: source pixel =
  // centre + d * (1 + k r^2), r normalised by the half width.
  const cv::Mat eye = src(cv::Rect(0, 0, 320, 240));
  cv::Mat mx(300, 400, CV_32F), my(300, 400, CV_32F);
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 400; ++x) {
      const double u = (x - 200) / 200.0, v = (y - 150) / 200.0;
      const double k = 1 + 0.22 * (u * u + v * v);
      mx.at<float>(y, x) = static_cast<float>(160 + u * k * 180);
      my.at<float>(y, x) = static_cast<float>(120 + v * k * 180);
    }
  cv::Mat warped, blurred;
  cv::remap(eye, warped, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::GaussianBlur(warped, blurred, {5, 5}, 1.0);
  const auto found = decodeMat(blurred);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].code, code);
}

TEST(FrameCode, DamagedBlockIsRejectedByTheChecksum) {
  core::StereoFrame f;
  drawSyntheticFrame(f, smallPattern(), 5, 123456789);
  // Invert one data cell of the left block: rows of cells start 3 cells into the block.
  cv::Mat m = asMat(f);
  const int cell = 8, x0 = 160 - 11 * cell, y0 = 120 - 52;
  cv::Mat c = m(cv::Rect(x0 + 3 * cell, y0 + 3 * cell, cell, cell));
  cv::bitwise_not(c, c);
  const auto found = findFrameCodes(viewOf(f));
  ASSERT_EQ(found.size(), 1u) << "only the intact right block should decode";
  EXPECT_GT(found[0].center_x_px, 320);
}

TEST(FrameCode, BlockTooBigForTheEyeIsAnError) {
  core::StereoFrame f;
  f.resize(200, 100, core::PixelFormat::kBgr8);
  auto st = drawFrameCode(f, {}, {});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("does not fit"), std::string::npos) << st.error().message;
  EXPECT_FALSE(drawFrameCode(f, {}, {.cell_px = 3}).ok());
}

TEST(SyntheticSource, PublishesDecodableFramesInOrder) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  auto source = makeSyntheticSource(smallPattern());
  ASSERT_TRUE(source.ok()) << source.error().message;
  (*source)->start(box);
  std::vector<FrameCode> codes;
  core::StereoFrame f;
  ASSERT_TRUE(eventually([&] {
    if (box.takeNewest(f)) {
      const auto found = findFrameCodes(viewOf(f));
      if (found.size() == 2 && found[0].code == found[1].code) codes.push_back(found[0].code);
      EXPECT_EQ(found.size(), 2u);
      if (!found.empty()) {
        EXPECT_EQ(found[0].code.capture_ns, f.capture_ns);
        EXPECT_EQ(found[0].code.frame_number, static_cast<std::uint32_t>(f.sequence));
      }
    }
    return codes.size() >= 5;
  }));
  EXPECT_EQ((*source)->status().state, core::SourceState::kRunning);
  (*source)->stop();
  EXPECT_EQ((*source)->status().state, core::SourceState::kStopped);
  for (std::size_t i = 1; i < codes.size(); ++i) {
    EXPECT_GT(codes[i].frame_number, codes[i - 1].frame_number);
    EXPECT_GT(codes[i].capture_ns, codes[i - 1].capture_ns);
  }
}

TEST(SyntheticSource, BadOptionsAreErrors) {
  SyntheticOptions o = smallPattern();
  o.width_px = 641;
  EXPECT_FALSE(makeSyntheticSource(o).ok());
  o = smallPattern();
  o.height_px = 60;  // code block 104 px tall does not fit
  auto r = makeSyntheticSource(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("does not fit"), std::string::npos);
}

// Writes `n` small frames, each filled with a grey level 8*i (so frame i is recognisable), as
// FFV1 in Matroska: the format `periscope record` writes.
fs::path writeTestVideo(const fs::path& dir, int n, const std::string& name = "clip.mkv") {
  const fs::path file = dir / name;
  cv::VideoWriter w(file.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 100,
                    cv::Size(64, 32), true);
  EXPECT_TRUE(w.isOpened());
  for (int i = 0; i < n; ++i) w.write(cv::Mat(32, 64, CV_8UC3, cv::Scalar::all(8 * i)));
  w.release();
  return file;
}

FileSourceOptions fastFile(const fs::path& path) {
  FileSourceOptions o;
  o.path = path;
  o.realtime = false;
  o.loop = false;
  o.retry_initial_ms = 20;
  o.retry_max_ms = 80;
  return o;
}

// Takes frames until the source leaves kRunning/kConnecting for good or `max` frames arrived.
std::vector<int> drainGreyLevels(core::StereoSource& source, core::FrameMailbox& box,
                                 core::SourceState until) {
  std::vector<int> levels;
  core::StereoFrame f;
  eventually([&] {
    while (box.takeNewest(f)) levels.push_back(f.pixels[0]);
    return source.status().state == until;
  });
  while (box.takeNewest(f)) levels.push_back(f.pixels[0]);
  return levels;
}

TEST(FileSource, PlaysAVideoToTheEndThenReportsEnded) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("video");
  const auto file = writeTestVideo(dir, 12);
  auto source = makeFileSource(fastFile(file));
  ASSERT_TRUE(source.ok()) << source.error().message;
  (*source)->start(box);
  const auto levels = drainGreyLevels(**source, box, core::SourceState::kEnded);
  const auto st = (*source)->status();
  EXPECT_EQ(st.state, core::SourceState::kEnded) << st.reason;
  EXPECT_EQ(st.frames, 12);
  EXPECT_NE(st.reason.find("12 frames"), std::string::npos) << st.reason;
  ASSERT_FALSE(levels.empty());
  EXPECT_EQ(levels.back(), 88) << "the last frame (grey 8*11) is the newest one taken";
  EXPECT_EQ(box.publishedCount(), 12u);
}

fs::path cutInHalf(const fs::path& whole, const fs::path& cut) {
  std::ifstream in(whole, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(cut, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  return cut;
}

TEST(FileSource, TruncatedFileWithoutLoopFailsOnceNamingTheFrameAndNeverReplays) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("truncated");
  const auto cut = cutInHalf(writeTestVideo(dir, 40), dir / "cut.mkv");
  auto source = makeFileSource(fastFile(cut));
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  const auto levels = drainGreyLevels(**source, box, core::SourceState::kFailed);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // time to (wrongly) reopen
  const core::SourceStatus st = (*source)->status();
  (*source)->stop();
  EXPECT_EQ(st.state, core::SourceState::kFailed) << st.reason;
  EXPECT_EQ(st.retries, 0) << "a one-shot replay is never reopened";
  EXPECT_GT(st.frames, 0) << "frames before the cut still play";
  EXPECT_LT(st.frames, 40);
  EXPECT_EQ(box.publishedCount(), static_cast<std::uint64_t>(st.frames)) << "nothing replayed";
  EXPECT_NE(st.reason.find("ended early at frame " + std::to_string(st.frames) + " of 40"),
            std::string::npos)
      << st.reason;
  EXPECT_NE(st.reason.find("cut.mkv"), std::string::npos) << st.reason;
  for (std::size_t i = 1; i < levels.size(); ++i) EXPECT_GT(levels[i], levels[i - 1]);
}

TEST(FileSource, TruncatedFileWithLoopIsNoSignalWithAReasonAndIsRetried) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("truncated_loop");
  const auto cut = cutInHalf(writeTestVideo(dir, 40), dir / "cut.mkv");
  auto o = fastFile(cut);
  o.loop = true;
  auto source = makeFileSource(o);
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  core::SourceStatus st;
  ASSERT_TRUE(eventually([&] {
    st = (*source)->status();
    return st.retries >= 2 && st.state == core::SourceState::kNoSignal;
  })) << st.reason;
  (*source)->stop();
  EXPECT_GE(st.failures, 2);
  EXPECT_NE(st.reason.find("truncated or corrupt"), std::string::npos) << st.reason;
}

TEST(FileSource, MissingOrNonVideoWithoutLoopFailsAtOnceWithTheReason) {
  const auto dir = tempDir("failed");
  std::ofstream(dir / "notes.mkv") << "not a video\n";
  std::ofstream(dir / "empty.mkv");
  for (const auto& [name, reason] : {std::pair{"absent.mkv", "does not exist"},
                                     std::pair{"notes.mkv", "is not a video FFmpeg can read"},
                                     std::pair{"empty.mkv", "is empty"}}) {
    core::FrameMailbox box;
    auto source = makeFileSource(fastFile(dir / name));
    ASSERT_TRUE(source.ok());
    const auto t0 = std::chrono::steady_clock::now();
    (*source)->start(box);
    ASSERT_TRUE(eventually([&] { return (*source)->status().state == core::SourceState::kFailed; }))
        << name << ": " << (*source)->status().reason;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5)) << name;
    const auto st = (*source)->status();
    EXPECT_NE(st.reason.find(reason), std::string::npos) << st.reason;
    EXPECT_NE(st.reason.find(name), std::string::npos) << st.reason;
  }
}

TEST(FileSource, OversizedImagesAreRefusedFromTheirHeaderBeforeDecoding) {
  const auto dir = tempDir("oversized");
  // Only a PNG signature and IHDR claiming 9000x9000: decoding it would fail, so a refusal that
  // names the size proves the header alone was read.
  const unsigned char png[] = {0x89, 'P', 'N',  'G',  '\r', '\n', 0x1A, '\n', 0,    0,
                               0,    13,  'I',  'H',  'D',  'R',  0,    0,    0x23, 0x28,
                               0,    0,   0x23, 0x28, 8,    2,    0,    0,    0};
  std::ofstream(dir / "f0.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png), sizeof png);
  core::FrameMailbox box;
  auto source = makeFileSource(fastFile(dir));
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  ASSERT_TRUE(eventually([&] { return (*source)->status().state == core::SourceState::kFailed; }));
  EXPECT_NE((*source)->status().reason.find("9000x9000 is above the limit"), std::string::npos)
      << (*source)->status().reason;
}

TEST(MediaInput, HeadersGiveTheSizeOfEveryFormatTheyKnow) {
  const auto dir = tempDir("headers");
  const cv::Mat img(37, 53, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* ext : {".png", ".jpg", ".bmp", ".ppm"}) {
    const auto file = dir / (std::string("x") + ext);
    ASSERT_TRUE(cv::imwrite(file.string(), img)) << ext;
    auto h = readImageHeader(file);
    ASSERT_TRUE(h.ok()) << ext << ": " << h.error().message;
    ASSERT_TRUE(h->has_value()) << ext;
    EXPECT_EQ((*h)->width_px, 53) << ext;
    EXPECT_EQ((*h)->height_px, 37) << ext;
  }
  std::ofstream(dir / "cut.png", std::ios::binary) << "\x89PNG\r\n\x1a\n";
  EXPECT_FALSE(readImageHeader(dir / "cut.png").ok());
  std::ofstream(dir / "other.bin") << "hello";
  auto other = readImageHeader(dir / "other.bin");
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other->has_value()) << "an unknown format is left to the decoder";
  EXPECT_FALSE(checkFrameSize(8193, 10, "x").ok());
  EXPECT_FALSE(checkFrameSize(8000, 8000, "x").ok()) << "64 Mpx is above the pixel limit";
  EXPECT_TRUE(checkFrameSize(7680, 2160, "x").ok());
  EXPECT_FALSE(checkFrameSize(0, 10, "x").ok());
}

TEST(MediaInput, FramePatternsCountFromZeroOrOneAndRefuseOtherConversions) {
  const auto dir = tempDir("pattern");
  for (int i = 1; i <= 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "f_%03d.png", i);
    std::ofstream(dir / name) << "x";
  }
  auto files = expandFramePattern((dir / "f_%03d.png").string());
  ASSERT_TRUE(files.ok()) << files.error().message;
  ASSERT_EQ(files->size(), 3u);
  EXPECT_EQ((*files)[0].filename(), "f_001.png");
  EXPECT_TRUE(isFramePattern("a_%d.png"));
  EXPECT_FALSE(isFramePattern("100%%.png"));
  EXPECT_FALSE(expandFramePattern((dir / "f_%s.png").string()).ok());
  EXPECT_FALSE(expandFramePattern((dir / "f_%d_%d.png").string()).ok());
  EXPECT_FALSE(expandFramePattern((dir / "g_%03d.png").string()).ok());
}

TEST(FileSource, ConsumerPacingStampsRecordedTimesAndPlaysPastAShortCsvWithAWarning) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("stamps");
  const auto file = writeTestVideo(dir, 12);  // 100 fps container
  {
    std::ofstream csv(dir / "clip.mkv.timestamps.csv");
    csv << "frame_index,seq_index,capture_ns,publish_ns\n";
    for (int i = 0; i < 5; ++i)
      csv << i << "," << i << "," << 5'000'000'000LL + i * 33'333'333LL << ",0\n";
    csv << "5,5,50000";  // a row torn by a kill: no newline
  }
  auto o = fastFile(file);
  o.wait_for_consumer = true;
  auto source = makeFileSource(o);
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  std::vector<core::TimestampNs> stamps;
  core::StereoFrame f;
  ASSERT_TRUE(eventually([&] {
    while (box.takeNewest(f)) stamps.push_back(f.capture_ns);
    return (*source)->status().state == core::SourceState::kEnded &&
           box.publishedCount() == box.takenCount();
  }));
  const auto st = (*source)->status();
  ASSERT_EQ(stamps.size(), 12u) << "every frame plays, not just those the CSV covers";
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(stamps[static_cast<std::size_t>(i)], 5'000'000'000LL + i * 33'333'333LL);
  for (std::size_t i = 5; i < stamps.size(); ++i)
    EXPECT_NEAR(static_cast<double>(stamps[i] - stamps[i - 1]), 10e6, 1.5e6)
        << "after the CSV, the container's 100 fps timing";
  EXPECT_NE(st.warning.find("5 rows for 12 frames"), std::string::npos) << st.warning;
  EXPECT_NEAR(st.frame_rate_hz, 30, 0.01) << "the rate the recorded intervals show";
}

TEST(FileSource, MissingPathIsNoSignalAndRecoversWhenTheFileAppears) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("missing");
  const auto file = dir / "later.mkv";
  auto o = fastFile(file);
  o.loop = true;
  auto source = makeFileSource(o);
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  ASSERT_TRUE(
      eventually([&] { return (*source)->status().state == core::SourceState::kNoSignal; }));
  const auto st = (*source)->status();
  EXPECT_NE(st.reason.find("does not exist"), std::string::npos) << st.reason;
  EXPECT_NE(st.reason.find(file.string()), std::string::npos) << st.reason;
  writeTestVideo(dir, 5, "staging.mkv");
  fs::rename(dir / "staging.mkv", file);
  EXPECT_TRUE(eventually([&] { return box.publishedCount() >= 10; })) << "recovers and loops";
  EXPECT_GE((*source)->status().retries, 1);
}

TEST(FileSource, ImageFolderWithTimestampsIsPacedInRealTimeAndLoops) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("folder");
  std::ofstream csv(dir / "timestamps.csv");
  csv << "frame_index,capture_ns\n";
  for (int i = 0; i < 4; ++i) {
    cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(),
                cv::Mat(16, 32, CV_8UC3, cv::Scalar::all(10 * i)));
    csv << i << "," << 1'000'000'000 + i * 20'000'000LL << "\n";  // 20 ms apart
  }
  csv.close();
  auto o = fastFile(dir);
  o.realtime = true;
  o.loop = true;
  auto source = makeFileSource(o);
  ASSERT_TRUE(source.ok());
  core::StereoFrame f;
  std::vector<core::TimestampNs> stamps;
  std::vector<int> levels;
  (*source)->start(box);
  ASSERT_TRUE(eventually([&] {
    if (box.takeNewest(f)) {
      stamps.push_back(f.capture_ns);
      levels.push_back(f.pixels[0]);
    }
    return stamps.size() >= 9;
  }));
  (*source)->stop();
  EXPECT_NE((*source)->status().detail.find("timestamps"), std::string::npos);
  // Realtime pacing: frame k is due 20 ms x k after the first (the schedule is absolute, and a
  // loop starts one interval after the last frame), and never released before it is due. A frame
  // released late by a busy machine shortens the gap to the next one, so single gaps prove
  // nothing; the span does. It can come short only by the first frame's own lateness, allowed
  // up to one interval here; unpaced, the nine frames take about a millisecond.
  const core::DurationNs span_ns = stamps.back() - stamps.front();
  EXPECT_GE(span_ns, static_cast<core::DurationNs>(stamps.size() - 2) * 20'000'000)
      << "the frames came faster than their recorded 20 ms";
  EXPECT_NE(std::find(levels.begin() + 4, levels.end(), 0), levels.end())
      << "looped back to frame 0";
}

TEST(FileSource, ConsumerPacingDeliversEveryFrameToASlowConsumer) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("consumer");
  auto o = fastFile(writeTestVideo(dir, 10));
  o.wait_for_consumer = true;
  auto source = makeFileSource(o);
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  std::vector<int> levels;
  core::StereoFrame f;
  ASSERT_TRUE(eventually([&] {
    if (box.takeNewest(f)) {
      levels.push_back(f.pixels[0]);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // slow consumer
    }
    return (*source)->status().state == core::SourceState::kEnded &&
           box.publishedCount() == box.takenCount();
  }));
  EXPECT_EQ(box.droppedCount(), 0u);
  ASSERT_EQ(levels.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(levels[static_cast<std::size_t>(i)], 8 * i);
}

TEST(FileSource, BadTimestampsFileIsANamedError) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("badcsv");
  const auto file = writeTestVideo(dir, 3);
  std::ofstream(dir / "clip.mkv.timestamps.csv") << "frame_index,capture_ns\n0,12x\n";
  auto source = makeFileSource(fastFile(file));
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  ASSERT_TRUE(eventually([&] { return (*source)->status().state == core::SourceState::kFailed; }));
  EXPECT_NE((*source)->status().reason.find("line 2"), std::string::npos)
      << (*source)->status().reason;
}

TEST(UvcSource, MissingDeviceIsAClearNoSignalState) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  UvcSourceOptions o;
  o.device = "/dev/video_periscope_absent";
  o.retry_initial_ms = 20;
  o.retry_max_ms = 40;
  auto source = makeUvcSource(o);
  ASSERT_TRUE(source.ok()) << source.error().message;
  (*source)->start(box);
  ASSERT_TRUE(eventually([&] { return (*source)->status().retries >= 2; }));
  const auto st = (*source)->status();
  EXPECT_EQ(st.state, core::SourceState::kNoSignal);
  EXPECT_NE(st.reason.find("/dev/video_periscope_absent does not exist"), std::string::npos)
      << st.reason;
  EXPECT_EQ(st.frames, 0);
  (*source)->stop();
  EXPECT_EQ((*source)->status().state, core::SourceState::kStopped);
}

TEST(UvcSource, PathThatIsNotACameraIsNoSignal) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  const auto dir = tempDir("notacamera");
  std::ofstream(dir / "video0") << "not a device";
  UvcSourceOptions o;
  o.device = (dir / "video0").string();
  auto source = makeUvcSource(o);
  ASSERT_TRUE(source.ok());
  (*source)->start(box);
  ASSERT_TRUE(
      eventually([&] { return (*source)->status().state == core::SourceState::kNoSignal; }));
  EXPECT_NE((*source)->status().reason.find("cannot open camera"), std::string::npos)
      << (*source)->status().reason;
}

TEST(UvcSource, BadOptionsAreErrors) {
  UvcSourceOptions o;
  o.device = "";
  EXPECT_FALSE(makeUvcSource(o).ok());
  o.device = "/dev/video0";
  o.width_px = 641;
  EXPECT_FALSE(makeUvcSource(o).ok());
}

SyntheticOptions eyePattern(double fps_hz) {
  SyntheticOptions o;
  o.width_px = 240;
  o.height_px = 120;
  o.fps_hz = fps_hz;
  o.frame_code = false;
  return o;
}

TEST(PairSource, PairsTwoEyesByNearestTimeAndReportsSkew) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  auto left = makeSyntheticSource(eyePattern(100));
  auto right = makeSyntheticSource(eyePattern(100));
  ASSERT_TRUE(left.ok() && right.ok());
  auto pair = makePairSource(std::move(*left), std::move(*right), 6.0);
  ASSERT_TRUE(pair.ok()) << pair.error().message;
  (*pair)->start(box);
  core::StereoFrame f;
  int taken = 0;
  ASSERT_TRUE(eventually([&] {
    if (box.takeNewest(f)) {
      ++taken;
      EXPECT_EQ(f.width_px, 480);
      EXPECT_EQ(f.height_px, 120);
    }
    return taken >= 10;
  }));
  const auto k = (*pair)->skewStats();
  const auto st = (*pair)->status();
  (*pair)->stop();
  EXPECT_EQ(st.state, core::SourceState::kRunning) << st.reason;
  EXPECT_GE(k.pairs, 10);
  EXPECT_LE(k.max_abs_skew_ns, core::msToNs(6.0)) << "no pair wider than the allowed skew";
  EXPECT_NE(st.detail.find("skew"), std::string::npos);
}

TEST(PairSource, AFailingEyeIsTheWholeSourcesStateNamingTheEye) {
  core::FrameMailbox box;  // declared first: it must outlive the source
  auto left = makeSyntheticSource(eyePattern(100));
  auto right = makeFileSource(fastFile(tempDir("pairmissing") / "absent.mkv"));
  ASSERT_TRUE(left.ok() && right.ok());
  auto pair = makePairSource(std::move(*left), std::move(*right), 6.0);
  ASSERT_TRUE(pair.ok());
  (*pair)->start(box);
  // A one-shot replay of a missing file fails for good; the pair says so, naming the eye.
  ASSERT_TRUE(eventually([&] { return (*pair)->status().state == core::SourceState::kFailed; }));
  EXPECT_EQ((*pair)->status().reason.rfind("right: ", 0), 0u) << (*pair)->status().reason;
  EXPECT_EQ(box.publishedCount(), 0u);
  EXPECT_FALSE(makePairSource(nullptr, nullptr, 5).ok());
}

TEST(Yuyv, KnownColoursAndFrameFormConvertInPlace) {
  // BT.601 limited range: (Y, U, V) = (235, 128, 128) white, (16, 128, 128) black,
  // (81, 90, 240) red, (145, 54, 34) green, (41, 240, 110) blue.
  const std::uint8_t yuv[5][3] = {
      {235, 128, 128}, {16, 128, 128}, {81, 90, 240}, {145, 54, 34}, {41, 240, 110}};
  const int rgb[5][3] = {{255, 255, 255}, {0, 0, 0}, {255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  core::StereoFrame in, out;
  in.resize(10, 1, core::PixelFormat::kYuyv);
  for (int i = 0; i < 5; ++i) {
    std::uint8_t* p = in.pixels.data() + 4 * i;
    p[0] = p[2] = yuv[i][0];
    p[1] = yuv[i][1];
    p[3] = yuv[i][2];
  }
  in.sequence = 42;
  in.capture_ns = 777;
  out.resize(10, 1, core::PixelFormat::kRgb8);
  const auto* buffer = out.pixels.data();
  convertYuyvToRgb(in, out);
  EXPECT_EQ(out.pixels.data(), buffer) << "the output buffer is reused";
  EXPECT_EQ(out.format, core::PixelFormat::kRgb8);
  EXPECT_EQ(out.sequence, 42);
  EXPECT_EQ(out.capture_ns, 777);
  for (int i = 0; i < 5; ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(out.pixels[6 * i + c], rgb[i][c], 3) << "colour " << i << " channel " << c;
      EXPECT_NEAR(out.pixels[6 * i + 3 + c], rgb[i][c], 3) << "colour " << i << " channel " << c;
    }
}

TEST(OpenSource, ConfigPicksTheBackendAndNamesBadKeys) {
  CaptureConfig c;
  c.source = CameraSource::kSynthetic;  // the default is the simulated cell's (not capture's)
  c.width_px = 640;
  c.height_px = 240;
  auto syn = openSource(c);
  ASSERT_TRUE(syn.ok()) << syn.error().message;
  EXPECT_EQ((*syn)->name(), "synthetic");
  c.source = CameraSource::kFile;
  auto file = openSource(c);
  ASSERT_FALSE(file.ok());
  EXPECT_NE(file.error().message.find("camera.file.path"), std::string::npos);
  c.file.path = "/nonexistent/rec.mkv";
  EXPECT_TRUE(openSource(c).ok()) << "a missing file is a runtime state (no signal or failed)";
  c.source = CameraSource::kPair;
  auto pair = openSource(c);
  ASSERT_TRUE(pair.ok()) << pair.error().message;
  EXPECT_NE((*pair)->name().find("/dev/video1"), std::string::npos);
  c.retry_max_ms = 10;
  EXPECT_FALSE(openSource(c).ok());
}

// network and virtual belong to other parts: capture refuses them by name (the camera registry
// in app/ opens them).
TEST(OpenSource, SourcesOfOtherPartsAreRefusedByName) {
  for (const auto& [name, source] : {std::pair{"network", CameraSource::kNetwork},
                                     std::pair{"virtual", CameraSource::kVirtual}}) {
    CaptureConfig c;
    c.source = source;
    auto r = openSource(c);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_NE(r.error().message.find("camera.source = \"" + std::string(name) +
                                     "\" is not a source capture opens"),
              std::string::npos)
        << r.error().message;
  }
}

}  // namespace
}  // namespace periscope::capture

namespace periscope::capture {
namespace {

TEST(Recorder, FfvAndPngRecordingsPlayBackThroughTheFileSourceWithTheirTimestamps) {
  for (const std::string name : {"rec.mkv", "rec_png"}) {
    const auto dir = tempDir("record");
    const auto out = dir / name;
    {
      auto rec = Recorder::open(out, 100);
      ASSERT_TRUE(rec.ok()) << rec.error().message;
      core::StereoFrame f;
      SyntheticOptions o;
      o.width_px = 480;
      o.height_px = 140;
      o.code_layout.cell_px = 6;
      for (int i = 0; i < 6; ++i) {
        drawSyntheticFrame(f, o, static_cast<std::uint32_t>(i), 1'000'000'000LL + i * 10'000'000LL);
        f.sequence = i;
        ASSERT_TRUE((*rec)->write(f).ok());
      }
      f.resize(100, 50, core::PixelFormat::kBgr8);
      EXPECT_FALSE((*rec)->write(f).ok()) << "a size change is refused";
      ASSERT_TRUE((*rec)->finish().ok());
      EXPECT_EQ((*rec)->framesWritten(), 6);
    }
    core::FrameMailbox box;
    auto source = makeFileSource(fastFile(out));
    ASSERT_TRUE(source.ok());
    (*source)->start(box);
    std::vector<FrameCode> codes;
    core::StereoFrame f;
    eventually([&] {
      while (box.takeNewest(f)) {
        const auto found = findFrameCodes(viewOf(f));
        if (!found.empty()) codes.push_back(found[0].code);
      }
      return (*source)->status().state == core::SourceState::kEnded;
    });
    while (box.takeNewest(f)) {
      const auto found = findFrameCodes(viewOf(f));
      if (!found.empty()) codes.push_back(found[0].code);
    }
    EXPECT_EQ((*source)->status().frames, 6) << name;
    EXPECT_NE((*source)->status().detail.find("timestamps"), std::string::npos) << name;
    ASSERT_FALSE(codes.empty()) << name;
    EXPECT_EQ(codes.back(), (FrameCode{1'050'000'000LL, 5}))
        << name << ": lossless, so the code survives";
  }
  EXPECT_FALSE(Recorder::open(tempDir("record_bad") / "x.avi", 60).ok());
}

// Decodable frames of a recording, counted by OpenCV's FFmpeg reader (or PNG files present).
std::size_t decodableFrames(const fs::path& rec) {
  std::size_t n = 0;
  if (fs::is_directory(rec)) {
    for (const auto& e : fs::directory_iterator(rec))
      if (e.path().extension() == ".png" && !cv::imread(e.path().string()).empty()) ++n;
    return n;
  }
  cv::VideoCapture cap(rec.string(), cv::CAP_FFMPEG);
  for (cv::Mat m; cap.read(m) && !m.empty();) ++n;
  return n;
}

std::size_t csvRows(const fs::path& csv) {
  std::ifstream in(csv);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n == 0 ? 0 : n - 1;
}

// Records synthetic frames until a write fails (at most `max`); the error message.
std::string recordUntilFailure(const fs::path& out, int max, std::int64_t* written) {
  auto rec = Recorder::open(out, 60);
  if (!rec) return "open failed: " + rec.error().message;
  core::StereoFrame f;
  SyntheticOptions o;
  o.width_px = 480;
  o.height_px = 140;
  o.code_layout.cell_px = 6;
  std::string error;
  for (int i = 0; i < max; ++i) {
    drawSyntheticFrame(f, o, static_cast<std::uint32_t>(i), 1'000'000'000LL + i * 16'666'667LL);
    f.sequence = i;
    if (auto st = (*rec)->write(f); !st) {
      error = st.error().message;
      break;
    }
  }
  (void)(*rec)->finish();
  *written = (*rec)->framesWritten();
  return error;
}

// ENOSPC for real: a 1 MiB tmpfs (needs root; the EFBIG test below needs nothing).
TEST(Recorder, ADiskFullStopsTheRecordingAtExactlyTheFramesThatPlay) {
  const auto dir = tempDir("enospc");
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=1m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "); Recorder.AFileSizeLimit... covers the same path";
  for (const std::string name : {"full.mkv", "full_png"}) {
    std::int64_t written = 0;
    const std::string error = recordUntilFailure(dir / name, 5000, &written);
    EXPECT_NE(error.find("No space left on device"), std::string::npos) << name << ": " << error;
    EXPECT_NE(error.find(std::to_string(written) + " frames are safely in"), std::string::npos)
        << error;
    EXPECT_GT(written, 0) << name;
    EXPECT_EQ(decodableFrames(dir / name), static_cast<std::size_t>(written)) << name;
    EXPECT_EQ(csvRows(defaultTimestampsPath(dir / name)), static_cast<std::size_t>(written))
        << name;
    fs::remove_all(dir / name);
    fs::remove(defaultTimestampsPath(dir / name));
  }
  ::umount(dir.c_str());
}

// The same through RLIMIT_FSIZE (EFBIG) in a child process: no privileges needed.
TEST(Recorder, AFileSizeLimitStopsTheRecordingAtExactlyTheFramesThatPlay) {
  const auto dir = tempDir("efbig");
  const auto out = dir / "limited.mkv";
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead of killing us
    rlimit limit{600 * 1024, 600 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::int64_t written = 0;
    const std::string error = recordUntilFailure(out, 5000, &written);
    const std::string report = std::to_string(written) + "\n" + error;
    (void)!::write(fds[1], report.data(), report.size());
    _exit(0);
  }
  ::close(fds[1]);
  std::string report;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;)
    report.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const std::int64_t written = std::stoll(report);
  EXPECT_NE(report.find("File too large"), std::string::npos) << report;
  EXPECT_GT(written, 0);
  EXPECT_EQ(decodableFrames(out), static_cast<std::size_t>(written)) << report;
  EXPECT_EQ(csvRows(defaultTimestampsPath(out)), static_cast<std::size_t>(written));
}

TEST(Recorder, DeclaresTheFrameRateItIsGivenAndLeavesNothingWhenNothingWasWritten) {
  const auto dir = tempDir("rate");
  {
    auto rec = Recorder::open(dir / "r.mkv", 60);
    ASSERT_TRUE(rec.ok());
    ASSERT_TRUE((*rec)->setFrameRate(30).ok());
    core::StereoFrame f;
    f.resize(64, 32, core::PixelFormat::kBgr8);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE((*rec)->write(f).ok());
    EXPECT_FALSE((*rec)->setFrameRate(25).ok()) << "fixed once frames are written";
    ASSERT_TRUE((*rec)->finish().ok());
  }
  cv::VideoCapture cap((dir / "r.mkv").string(), cv::CAP_FFMPEG);
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 30, 1e-6);
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FRAME_COUNT), 3, 0.5);
  for (const std::string name : {"none.mkv", "none_png"}) {
    auto rec = Recorder::open(dir / name, 60);
    ASSERT_TRUE(rec.ok());
    ASSERT_TRUE((*rec)->finish().ok());
    EXPECT_FALSE(fs::exists(dir / name)) << name;
    EXPECT_FALSE(fs::exists(defaultTimestampsPath(dir / name))) << name;
  }
}

}  // namespace
}  // namespace periscope::capture
