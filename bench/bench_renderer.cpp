// bench/bench_renderer.cpp — offline distortion of a 1280x480 frame to 1920x1080 and 2160x1200
// (the DK2's screen at both resolutions): the GPU pass (EGL headless) with the distortion mesh
// (the default), the per-pixel lens table and the whole mapping per pixel, next to cv::remap
// doing the same mapping on the CPU, in one run. range(0) is the display width, range(1) its
// height. The goal: the default GPU path at most 1.5x cv::remap's time (compare the rows).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/camera_model.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/headless_context.h"

namespace {

using namespace periscope;

renderer::DistortionSetup dk2Setup(int display_w_px = 1920, int display_h_px = 1080) {
  renderer::ViewOptions v;
  v.delta_R[0] = v.delta_R[1] = renderer::viewRotationFromYawPitchRollDeg(3, -2, 1);
  auto s = renderer::makeDistortionSetup(
      renderer::withResolution(renderer::dk2Profile(), display_w_px, display_h_px),
      core::approximateOvrvisionCalibration(), v);
  return *s;  // the built-in profile and default camera are valid
}

core::StereoFrame testFrame() {
  core::StereoFrame f;
  f.resize(1280, 480, core::PixelFormat::kBgr8);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 1280; ++x) {
      std::uint8_t* p = f.row(y) + 3 * x;
      p[0] = static_cast<std::uint8_t>(x), p[1] = static_cast<std::uint8_t>(y),
      p[2] = static_cast<std::uint8_t>(((x / 16) + (y / 16)) % 2 ? 220 : 30);
    }
  return f;
}

// Upload + distortion pass + glFinish per frame; GPU time from the timer-query ring.
void gpuDistortion(benchmark::State& state, bool lens_table, int mesh_cell_px = 0) {
  auto ctx = renderer::HeadlessContext::create();
  if (!ctx) {
    state.SkipWithError(ctx.error().message.c_str());
    return;
  }
  const auto setup = dk2Setup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  renderer::GpuRendererOptions options;
  options.lens_table = lens_table;
  options.mesh_cell_px = mesh_cell_px;
  // PERISCOPE_SHADER_DIR: try shader edits without rebuilding.
  if (const char* dir = std::getenv("PERISCOPE_SHADER_DIR")) options.shader_dir = dir;
  auto r = renderer::DistortionRenderer::create(setup, core::PixelFormat::kBgr8, options);
  auto target = renderer::OffscreenTarget::create(setup.display_w_px, setup.display_h_px);
  if (!r || !target) {
    state.SkipWithError(r ? target.error().message.c_str() : r.error().message.c_str());
    return;
  }
  (*target)->bind();
  const auto frame = testFrame();
  double gpu_ms = 0, upload_ms = 0;
  int gpu_n = 0;
  std::int64_t last = -1;
  for (auto _ : state) {
    if (!(*r)->upload(frame).ok()) state.SkipWithError("upload failed");
    (*r)->draw();
    (*r)->finish();
    const auto& t = (*r)->timing();
    upload_ms += t.upload_ms;
    if (t.gpu_display_index > last) {
      last = t.gpu_display_index;
      gpu_ms += t.gpu_ms;
      ++gpu_n;
    }
  }
  state.counters["gpu_ms"] = gpu_n ? gpu_ms / gpu_n : -1;
  state.counters["upload_ms"] = upload_ms / static_cast<double>(state.iterations());
  if (mesh_cell_px > 0) state.counters["mesh_cell_px"] = (*r)->meshCellPx();
  state.SetLabel((*ctx)->description());
}

// The per-pixel lens table (renderer.mesh_cell_px = 0): rotation + camera model per pixel.
void BM_GpuDistortion(benchmark::State& state) {
  gpuDistortion(state, true);
}
BENCHMARK(BM_GpuDistortion)
    ->Args({1920, 1080})
    ->Args({2160, 1200})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(2.0);

// The distortion mesh (the default): rotation and camera model per vertex, a vertex every range(2)
// display pixels at most (the mesh_cell_px counter: as refined for the 0.06 px tolerance).
void BM_GpuDistortionMesh(benchmark::State& state) {
  gpuDistortion(state, true, static_cast<int>(state.range(2)));
}
BENCHMARK(BM_GpuDistortionMesh)
    ->Args({1920, 1080, 16})
    ->Args({1920, 1080, 8})
    ->Args({2160, 1200, 16})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(2.0);

// The one-pass shader (renderer.lens_table = false): the whole mapping per pixel and channel.
void BM_GpuDistortionDirect(benchmark::State& state) {
  gpuDistortion(state, false);
}
BENCHMARK(BM_GpuDistortionDirect)
    ->Args({1920, 1080})
    ->Args({2160, 1200})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(2.0);

// cv::remap with the same mapping: one precomputed fixed-point map per colour channel
// (chromatic aberration), two threads, bilinear, black outside.
void BM_CvRemapSameMapping(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto setup = dk2Setup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const auto frame = testFrame();
  const cv::Mat src(frame.height_px, frame.width_px, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.pixels.data()));
  std::vector<cv::Mat> planes;
  cv::split(src, planes);  // B, G, R
  std::array<cv::Mat, 3> map1, map2;
  for (int c = 0; c < 3; ++c) {  // channel c = R, G, B; OpenCV plane 2 - c
    std::vector<float> mx, my;
    renderer::buildRemapTables(setup, c, mx, my);
    cv::Mat fx(setup.display_h_px, setup.display_w_px, CV_32F, mx.data());
    cv::Mat fy(setup.display_h_px, setup.display_w_px, CV_32F, my.data());
    cv::convertMaps(fx, fy, map1[static_cast<std::size_t>(c)], map2[static_cast<std::size_t>(c)],
                    CV_16SC2);
  }
  std::array<cv::Mat, 3> out;
  cv::Mat merged;
  for (auto _ : state) {
    for (int c = 0; c < 3; ++c)
      cv::remap(planes[static_cast<std::size_t>(2 - c)], out[static_cast<std::size_t>(2 - c)],
                map1[static_cast<std::size_t>(c)], map2[static_cast<std::size_t>(c)],
                cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::merge(out.data(), 3, merged);
    benchmark::DoNotOptimize(merged.data);
  }
}
BENCHMARK(BM_CvRemapSameMapping)
    ->Args({1920, 1080})
    ->Args({2160, 1200})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(2.0);

// cv::remap with one map for all three channels (no chromatic aberration): the usual baseline.
void BM_CvRemapOneMap(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto setup = dk2Setup();
  const auto frame = testFrame();
  const cv::Mat src(frame.height_px, frame.width_px, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.pixels.data()));
  std::vector<float> mx, my;
  renderer::buildRemapTables(setup, 1, mx, my);
  cv::Mat fx(setup.display_h_px, setup.display_w_px, CV_32F, mx.data());
  cv::Mat fy(setup.display_h_px, setup.display_w_px, CV_32F, my.data());
  cv::Mat map1, map2, out;
  cv::convertMaps(fx, fy, map1, map2, CV_16SC2);
  for (auto _ : state) {
    cv::remap(src, out, map1, map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_CvRemapOneMap)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace
