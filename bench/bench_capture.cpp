// bench/bench_capture.cpp — capture speed: YUYV->RGB, frame code draw/find, mailbox handoff,
// and capture-to-mailbox latency and throughput of the synthetic and file sources.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "capture/file_source.h"
#include "capture/frame_code.h"
#include "capture/src/yuyv.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/frame_mailbox.h"

namespace periscope::capture {
namespace {

void BM_YuyvToRgb(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  cv::Mat yuyv(h, w, CV_8UC2);
  cv::randu(yuyv, 0, 255);
  cv::Mat rgb(h, w, CV_8UC3);
  for (auto _ : state) {
    convertYuyvToRgb(yuyv.data, yuyv.step, rgb.data, rgb.step, w, h);
    benchmark::DoNotOptimize(rgb.data);
  }
  state.SetBytesProcessed(state.iterations() * w * h * 2);
  state.counters["Mpix/s"] = benchmark::Counter(
      static_cast<double>(w) * h * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_YuyvToRgb)->Args({1280, 480})->Args({2560, 1920})->Unit(benchmark::kMillisecond);

void BM_SyntheticFrameWithCode(benchmark::State& state) {
  SyntheticOptions o;  // 1280x480 BGR8
  core::StereoFrame f;
  std::uint32_t n = 0;
  for (auto _ : state) drawSyntheticFrame(f, o, n++, core::Clock::nowNs());
  benchmark::DoNotOptimize(f.pixels.data());
}
BENCHMARK(BM_SyntheticFrameWithCode)->Unit(benchmark::kMicrosecond);

void BM_FindFrameCodes(benchmark::State& state) {
  SyntheticOptions o;
  core::StereoFrame f;
  drawSyntheticFrame(f, o, 1, 123456789);
  std::size_t found = 0;
  for (auto _ : state) found = findFrameCodes(viewOf(f)).size();
  state.counters["found"] = static_cast<double>(found);
}
BENCHMARK(BM_FindFrameCodes)->Unit(benchmark::kMillisecond);

void BM_MailboxPublishTake(benchmark::State& state) {
  core::FrameMailbox box;
  core::StereoFrame producer, consumer;
  for (auto _ : state) {
    producer.resize(1280, 480, core::PixelFormat::kBgr8);
    box.publish(producer);
    benchmark::DoNotOptimize(box.takeNewest(consumer));
  }
}
BENCHMARK(BM_MailboxPublishTake)->Unit(benchmark::kNanosecond);

// Runs a source for 1 s with a consumer polling every 0.2 ms; reports frames/s published and
// the mean capture->publish and publish->take delays.
void runSource(benchmark::State& state, core::StereoSource& source) {
  for (auto _ : state) {
    core::FrameMailbox box;
    core::StereoFrame f;
    double capture_to_publish_us = 0, publish_to_take_us = 0;
    std::int64_t taken = 0;
    source.start(box);
    const core::TimestampNs end = core::Clock::nowNs() + core::kNsPerS;
    while (core::Clock::nowNs() < end) {
      if (box.takeNewest(f)) {
        const core::TimestampNs now = core::Clock::nowNs();
        capture_to_publish_us += core::nsToUs(f.publish_ns - f.capture_ns);
        publish_to_take_us += core::nsToUs(now - f.publish_ns);
        ++taken;
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    source.stop();
    state.counters["published_fps"] = static_cast<double>(box.publishedCount());
    state.counters["taken_fps"] = static_cast<double>(taken);
    state.counters["capture_to_publish_us"] = taken ? capture_to_publish_us / taken : 0;
    state.counters["publish_to_take_us"] = taken ? publish_to_take_us / taken : 0;
  }
}

void BM_SyntheticSource(benchmark::State& state) {
  SyntheticOptions o;
  o.fps_hz = static_cast<double>(state.range(0));  // 0: as fast as it draws
  auto source = makeSyntheticSource(o);
  if (!source) return state.SkipWithError(source.error().message.c_str());
  runSource(state, **source);
}
BENCHMARK(BM_SyntheticSource)->Arg(0)->Arg(60)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_FileSourceFfv1(benchmark::State& state) {
  const auto file = std::filesystem::temp_directory_path() / "periscope_bench_capture.mkv";
  {
    cv::VideoWriter w(file.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                      60, cv::Size(1280, 480), true);
    SyntheticOptions o;
    core::StereoFrame f;
    for (int i = 0; i < 30; ++i) {
      drawSyntheticFrame(f, o, static_cast<std::uint32_t>(i), 0);
      w.write(cv::Mat(480, 1280, CV_8UC3, f.pixels.data()));
    }
  }
  FileSourceOptions o;
  o.path = file;
  o.realtime = state.range(0) != 0;
  o.loop = true;
  auto source = makeFileSource(o);
  if (!source) return state.SkipWithError(source.error().message.c_str());
  runSource(state, **source);
}
BENCHMARK(BM_FileSourceFfv1)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace periscope::capture
