// tests/test_capture.cpp — capture: mailbox, frame code, sources (synthetic, file, uvc, pair),
// YUYV conversion, recording and calibration files.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <thread>

#include "capture/frame_code.h"
#include "capture/frame_mailbox.h"
#include "capture/synthetic_source.h"

namespace periscope::capture {
namespace {

namespace fs = std::filesystem;

[[maybe_unused]] fs::path tempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("periscope_test_capture_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Polls `pred` for up to `timeout_s` (generous: the machine is shared and loaded).
template <class Pred>
bool eventually(Pred pred, double timeout_s = 20) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

core::StereoFrame numberedFrame(std::int64_t seq) {
  core::StereoFrame f;
  f.resize(8, 2, core::PixelFormat::kGray8);
  f.sequence = seq;
  f.pixels[0] = static_cast<std::uint8_t>(seq);
  return f;
}

TEST(FrameMailbox, EmptyMailboxGivesNothing) {
  FrameMailbox box;
  core::StereoFrame out;
  EXPECT_FALSE(box.takeNewest(out));
}

TEST(FrameMailbox, ConsumerGetsNewestAndOlderOnesCountAsDropped) {
  FrameMailbox box;
  for (int i = 1; i <= 3; ++i) {
    auto f = numberedFrame(i);
    box.publish(f);
  }
  core::StereoFrame out;
  ASSERT_TRUE(box.takeNewest(out));
  EXPECT_EQ(out.sequence, 3);
  EXPECT_EQ(out.pixels[0], 3);
  EXPECT_GT(out.publish_ns, 0);
  EXPECT_EQ(box.droppedCount(), 2u);
  EXPECT_FALSE(box.takeNewest(out)) << "the same frame is never handed out twice";
  auto f = numberedFrame(4);
  box.publish(f);
  ASSERT_TRUE(box.takeNewest(out));
  EXPECT_EQ(out.sequence, 4);
  EXPECT_EQ(box.publishedCount(), 4u);
  EXPECT_EQ(box.takenCount(), 2u);
  EXPECT_EQ(box.droppedCount(), 2u);
}

TEST(FrameMailbox, BuffersAreRecycledWithoutAllocationOnceWarm) {
  FrameMailbox box;
  core::StereoFrame producer, consumer;
  std::set<const std::uint8_t*> warm, later;
  for (int i = 0; i < 60; ++i) {
    producer.resize(64, 8, core::PixelFormat::kBgr8);
    producer.sequence = i;
    auto& seen = i < 20 ? warm : later;
    seen.insert(producer.pixels.data());
    box.publish(producer);
    if (i % 3 == 0) {
      ASSERT_TRUE(box.takeNewest(consumer));
    }
    seen.insert(consumer.pixels.data());
  }
  // Five frames exist (producer, consumer, three slots); once each buffer has been sized, the
  // same buffers keep circulating and no new one is ever allocated.
  for (const auto* p : later) EXPECT_TRUE(warm.count(p)) << "a buffer was allocated after warm-up";
  EXPECT_LE(later.size(), 5u);
}

TEST(FrameMailbox, FastProducerSlowConsumerAlwaysSeesNewerFramesAndCountsDrops) {
  FrameMailbox box;
  constexpr int kFrames = 20000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    core::StereoFrame f;
    for (int i = 1; i <= kFrames; ++i) {
      f.resize(16, 4, core::PixelFormat::kGray8);
      f.sequence = i;
      std::fill(f.pixels.begin(), f.pixels.end(), static_cast<std::uint8_t>(i));
      box.publish(f);
    }
    done = true;
  });
  core::StereoFrame out;
  std::int64_t last = 0;
  std::uint64_t taken = 0;
  bool consistent = true;
  while (!done || last < kFrames) {
    if (box.takeNewest(out)) {
      if (out.sequence <= last) consistent = false;
      for (auto p : out.pixels) {
        if (p != static_cast<std::uint8_t>(out.sequence)) consistent = false;  // torn frame
      }
      last = out.sequence;
      ++taken;
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // slow consumer
    }
  }
  producer.join();
  EXPECT_TRUE(consistent) << "frames must arrive newer each time and never torn";
  EXPECT_EQ(last, kFrames) << "the last frame is always delivered";
  EXPECT_EQ(box.takenCount(), taken);
  EXPECT_EQ(box.droppedCount() + taken, static_cast<std::uint64_t>(kFrames));
  EXPECT_GT(box.droppedCount(), 0u);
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
  auto source = makeSyntheticSource(smallPattern());
  ASSERT_TRUE(source.ok()) << source.error().message;
  FrameMailbox box;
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
  EXPECT_EQ((*source)->status().state, SourceState::kRunning);
  (*source)->stop();
  EXPECT_EQ((*source)->status().state, SourceState::kStopped);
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

}  // namespace
}  // namespace periscope::capture
