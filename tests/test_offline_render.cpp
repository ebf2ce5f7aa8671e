// tests/test_offline_render.cpp — the offline renderer's engine without files (frames from
// memory): options checked before the camera model is read, every frame drawn and handed on
// in order, a set compared with itself is identical and with another is below, limits and
// errors that name the frame, the summary, and the GPU path against the CPU reference.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "renderer/offline_render.h"
#include "renderer_test_support.h"

namespace periscope::renderer {
namespace {

// A moving grid on a grey field, BGR8, 320x120 (smallCalibration's side-by-side size).
core::StereoFrame gridFrame(int i) {
  core::StereoFrame f;
  f.resize(320, 120, core::PixelFormat::kBgr8);
  for (int y = 0; y < f.height_px; ++y)
    for (int x = 0; x < f.width_px; ++x) {
      std::uint8_t* p = f.row(y) + 3 * x;
      const bool line = (x + 3 * i) % 16 < 2 || y % 16 < 2;
      p[0] = line ? 250 : 40;
      p[1] = line ? 250 : static_cast<std::uint8_t>(x % 200);
      p[2] = line ? 250 : static_cast<std::uint8_t>(y * 2);
    }
  return f;
}

class MemoryFrames : public OfflineFrames {
 public:
  explicit MemoryFrames(int count, int fail_at = -1) : count_(count), fail_at_(fail_at) {}
  core::Result<bool> next(core::StereoFrame& frame) override {
    const int i = next_++;
    if (i == fail_at_) return core::Error{describe(i) + ": unreadable"};
    if (i >= count_) return false;
    frame = gridFrame(i);
    return true;
  }
  std::string describe(int index) const override { return "memory frame " + std::to_string(index); }
  std::string truncation() const override { return {}; }
  std::string name() const override { return "input 'memory'"; }

 private:
  int count_, fail_at_, next_ = 0;
};

class KeepingSink : public OfflineSink {
 public:
  core::Status write(int index, const core::StereoFrame& display) override {
    if (index == fail_at) return core::Error{"disk full at " + std::to_string(index)};
    indices.push_back(index);
    images.push_back(display);
    return {};
  }
  void record(const OfflineFrameStats& s) override { stats.push_back(s); }
  std::vector<int> indices;
  std::vector<core::StereoFrame> images;
  std::vector<OfflineFrameStats> stats;
  int fail_at = -1;
};

// A reference set from memory: the display images given, each as BGR8 (as files read back are).
class MemoryReference : public OfflineReference {
 public:
  explicit MemoryReference(const std::vector<core::StereoFrame>& rgb) {
    for (const auto& f : rgb) {
      core::StereoFrame bgr = f;
      bgr.format = core::PixelFormat::kBgr8;
      for (std::size_t i = 0; i + 2 < bgr.pixels.size(); i += 3)
        std::swap(bgr.pixels[i], bgr.pixels[i + 2]);
      frames.push_back(bgr);
    }
  }
  core::Status frame(int index, core::StereoFrame& out) override {
    if (index >= static_cast<int>(frames.size())) return core::Error{describe(index) + " missing"};
    out = frames[static_cast<std::size_t>(index)];
    return {};
  }
  std::string describe(int index) const override { return "ref " + std::to_string(index); }
  std::vector<core::StereoFrame> frames;
};

OfflineRenderOptions smallOptions(bool reference = true) {
  OfflineRenderOptions o;
  o.display_size = "64x36";
  o.rotation = "5,-3,2";
  o.reference = reference;
  return o;
}

CameraModelLoader smallCamera() {
  return [] { return core::Result<core::StereoCalibration>(test::smallCalibration()); };
}

OfflinePlan plan(const OfflineRenderOptions& o) {
  auto p = planOfflineRender(o, smallCamera());
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.ok() ? *p : OfflinePlan{};
}

TEST(OfflineRender, OptionsAreCheckedBeforeTheCameraModelIsRead) {
  int loads = 0;
  const CameraModelLoader counting = [&] {
    ++loads;
    return core::Result<core::StereoCalibration>(core::Error{"camera.calibration_file: absent"});
  };
  for (const auto& [size, rotation, flag] :
       {std::tuple{"64x36", "5,x", "--rotation"}, std::tuple{"64x36", "0,0,181", "--rotation"},
        std::tuple{"63x36", "", "--display-size"}, std::tuple{"20000x36", "", "--display-size"}}) {
    OfflineRenderOptions o = smallOptions();
    o.display_size = size;
    o.rotation = rotation;
    auto p = planOfflineRender(o, counting);
    ASSERT_FALSE(p.ok()) << size << " " << rotation;
    EXPECT_NE(p.error().message.find(flag), std::string::npos) << p.error().message;
  }
  EXPECT_EQ(loads, 0) << "a bad option is reported before any calibration file is read";
  auto p = planOfflineRender(smallOptions(), counting);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(loads, 1);
  EXPECT_EQ(p.error().message, "camera.calibration_file: absent");
}

TEST(OfflineRender, TheReferenceDrawsEveryFrameAndHandsEachOnInOrder) {
  const OfflineRenderOptions o = smallOptions();
  const OfflinePlan pl = plan(o);
  EXPECT_EQ(pl.setup.frame_w_px, 320);
  EXPECT_EQ(pl.setup.display_w_px, 64);
  MemoryFrames in(3);
  KeepingSink sink;
  std::ostringstream report;
  auto tally = renderOffline(pl, o, in, sink, nullptr, report);
  ASSERT_TRUE(tally.ok()) << tally.error().message;
  EXPECT_EQ(tally->count, 3);
  EXPECT_EQ(sink.indices, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(sink.stats.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(sink.stats[static_cast<std::size_t>(i)].index, i);
    EXPECT_EQ(sink.stats[static_cast<std::size_t>(i)].gpu_ms, -1) << "no GPU on the reference";
    const auto& img = sink.images[static_cast<std::size_t>(i)];
    EXPECT_EQ(img.format, core::PixelFormat::kRgb8);
    EXPECT_EQ(img.width_px, 64);
    EXPECT_EQ(img.height_px, 36);
  }
  EXPECT_NE(sink.images[0].pixels, sink.images[1].pixels) << "each frame drawn from its own input";
  EXPECT_TRUE(report.str().empty()) << "nothing compared, nothing printed: " << report.str();
}

TEST(OfflineRender, ASetComparedWithItselfIsIdenticalAndWithAnotherIsBelow) {
  const OfflineRenderOptions o = smallOptions();
  const OfflinePlan pl = plan(o);
  MemoryFrames first(3);
  KeepingSink rendered;
  std::ostringstream ignored;
  ASSERT_TRUE(renderOffline(pl, o, first, rendered, nullptr, ignored).ok());

  MemoryReference same(rendered.images);
  MemoryFrames again(3);
  KeepingSink sink;
  std::ostringstream report;
  auto tally = renderOffline(pl, o, again, sink, &same, report);
  ASSERT_TRUE(tally.ok()) << tally.error().message;
  EXPECT_TRUE(std::isinf(tally->min_psnr_db)) << tally->min_psnr_db;
  EXPECT_EQ(tally->below, 0);
  EXPECT_NE(report.str().find("frame 2 psnr_db inf\n"), std::string::npos) << report.str();

  MemoryReference other(rendered.images);
  for (auto& f : other.frames)
    for (auto& b : f.pixels) b = static_cast<std::uint8_t>(255 - b);
  MemoryFrames third(3);
  std::ostringstream below;
  tally = renderOffline(pl, o, third, sink, &other, below);
  ASSERT_TRUE(tally.ok()) << tally.error().message;
  EXPECT_EQ(tally->below, 3);
  EXPECT_LT(tally->min_psnr_db, 20);
  EXPECT_NE(below.str().find("frame 0 psnr_db "), std::string::npos) << below.str();
  EXPECT_NE(below.str().find(" BELOW\n"), std::string::npos) << below.str();
}

TEST(OfflineRender, LimitsAndErrorsNameTheFrame) {
  const OfflineRenderOptions all = smallOptions();
  const OfflinePlan pl = plan(all);
  std::ostringstream report;
  OfflineRenderOptions two = all;
  two.max_frames = 2;
  MemoryFrames five(5);
  KeepingSink sink;
  auto tally = renderOffline(pl, two, five, sink, nullptr, report);
  ASSERT_TRUE(tally.ok());
  EXPECT_EQ(tally->count, 2);
  EXPECT_EQ(sink.indices.size(), 2u);

  MemoryFrames broken(5, 1);
  auto e = renderOffline(pl, all, broken, sink, nullptr, report);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, "memory frame 1: unreadable");

  MemoryFrames none(0);
  e = renderOffline(pl, all, none, sink, nullptr, report);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, "input 'memory' holds no frames");

  KeepingSink full;
  full.fail_at = 1;
  MemoryFrames three(3);
  e = renderOffline(pl, all, three, full, nullptr, report);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, "disk full at 1");

  MemoryReference short_set({});
  MemoryFrames one(1);
  e = renderOffline(pl, all, one, sink, &short_set, report);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message, "compare: ref 0 missing");

  core::StereoFrame wrong;
  wrong.resize(8, 8, core::PixelFormat::kRgb8);
  MemoryReference other_size({wrong});
  MemoryFrames again(1);
  e = renderOffline(pl, all, again, sink, &other_size, report);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message.rfind("compare: ref 0: ", 0), 0u) << e.error().message;
}

TEST(OfflineRender, TheSummaryNamesSizeProfilePathAndComparison) {
  const OfflineRenderOptions o = smallOptions();
  const OfflinePlan pl = plan(o);
  OfflineTally t;
  t.count = 3;
  t.elapsed_s = 1.5;
  t.below = 1;
  t.min_psnr_db = 33.5;
  std::ostringstream out;
  writeOfflineSummary(out, pl, o, t, true);
  EXPECT_EQ(out.str(), "rendered 3 frames 64x36 (" + pl.profile.name +
                           ", CPU reference) at 2 frames/s\nmin psnr_db 33.5, 1 frames below 40\n");
  OfflineRenderOptions gpu = o;
  gpu.reference = false;
  std::ostringstream g;
  writeOfflineSummary(g, pl, gpu, t, false);
  EXPECT_NE(g.str().find("GPU ms/frame unavailable (no timer query results)"), std::string::npos);
  t.gpu_ms_sum = 3;
  t.gpu_ms_count = 2;
  std::ostringstream g2;
  writeOfflineSummary(g2, pl, gpu, t, false);
  EXPECT_NE(g2.str().find("GPU ms/frame 1.5 (timer queries, 2 frames)"), std::string::npos)
      << g2.str();
}

// Headless EGL as the Gpu tests of test_renderer.cpp: the GPU path's images match the CPU
// reference's above 40 dB.
TEST(OfflineRender, TheGpuPathMatchesTheReference) {
  const OfflineRenderOptions ref = smallOptions(true);
  const OfflinePlan pl = plan(ref);
  MemoryFrames first(3);
  KeepingSink reference;
  std::ostringstream ignored;
  ASSERT_TRUE(renderOffline(pl, ref, first, reference, nullptr, ignored).ok());
  OfflineRenderOptions gpu = smallOptions(false);
  gpu.min_psnr_db = 40;
  MemoryReference compare(reference.images);
  MemoryFrames again(3);
  KeepingSink sink;
  std::ostringstream report;
  auto tally = renderOffline(pl, gpu, again, sink, &compare, report);
  ASSERT_TRUE(tally.ok()) << tally.error().message;
  EXPECT_EQ(tally->count, 3);
  EXPECT_EQ(tally->below, 0) << report.str();
  EXPECT_GT(tally->min_psnr_db, 40) << report.str();
  ASSERT_EQ(sink.stats.size(), 3u);
  EXPECT_GE(sink.stats[0].upload_ms, 0);
}

}  // namespace
}  // namespace periscope::renderer
