// renderer/src/offline_render.cpp — the offline renderer: plan, GPU path or CPU reference, the
// frame loop, PSNR comparison and the summary.
#include "renderer/offline_render.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>

#include "core/clock.h"
#include "core/stop_signal.h"
#include "renderer/distortion_renderer.h"
#include "renderer/headless_context.h"
#include "renderer/image.h"

namespace periscope::renderer {

core::Result<std::array<double, 3>> parseViewRotationDeg(const std::string& text) {
  std::array<double, 3> v{0, 0, 0};
  if (text.empty()) return v;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || !in.eof())
    return core::Error{"--rotation '" + text + "': expected yaw,pitch,roll in degrees"};
  for (double d : v)
    if (!(std::abs(d) <= 180))
      return core::Error{"--rotation '" + text + "': each angle must be within -180..180 degrees"};
  return v;
}

core::Result<std::pair<int, int>> parseDisplaySize(const std::string& text) {
  int w = 0, h = 0;
  char x = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || x != 'x' || !in.eof() || w < 2 || h < 1 || w % 2 != 0)
    return core::Error{"--display-size '" + text + "': expected WIDTHxHEIGHT with an even width"};
  if (w > 16384 || h > 16384)
    return core::Error{"--display-size '" + text + "': at most 16384 on each side"};
  return std::make_pair(w, h);
}

core::Result<OfflinePlan> planOfflineRender(const OfflineRenderOptions& o,
                                            const CameraModelLoader& camera_model) {
  auto profile = resolveHmdProfile(o.hmd);
  if (!profile) return profile.error();
  OfflinePlan plan;
  plan.profile = std::move(*profile);
  if (!o.display_size.empty()) {
    auto size = parseDisplaySize(o.display_size);
    if (!size) return size.error();
    plan.profile = withResolution(plan.profile, size->first, size->second);
  }
  auto rotation = parseViewRotationDeg(o.rotation);
  if (!rotation) return rotation.error();
  auto calibration = camera_model();
  if (!calibration) return calibration.error();
  plan.view.delta_R[0] = plan.view.delta_R[1] =
      viewRotationFromYawPitchRollDeg((*rotation)[0], (*rotation)[1], (*rotation)[2]);
  plan.view.alignment_deg = o.renderer.alignment_deg;
  plan.view.edge_fade_px = o.renderer.edge_fade_px;
  auto setup = makeDistortionSetup(plan.profile, *calibration, plan.view);
  if (!setup) return setup.error();
  plan.setup = std::move(*setup);
  return plan;
}

namespace {

// The GPU path: a headless context, the distortion renderer and the target it draws into.
struct GpuPath {
  std::unique_ptr<HeadlessContext> context;
  std::unique_ptr<DistortionRenderer> renderer;
  std::unique_ptr<OffscreenTarget> target;
  // Timer-query results arrive a frame or more late; each display index is counted once.
  double gpu_ms_sum = 0;
  int gpu_ms_count = 0;
  std::int64_t last_gpu_index = -1;

  static core::Result<GpuPath> create(const RendererConfig& cfg, const DistortionSetup& setup) {
    GpuPath g;
    auto ctx = HeadlessContext::create();
    if (!ctx) return ctx.error();
    g.context = std::move(*ctx);
    spdlog::info("GL: {}", g.context->description());
    auto r = DistortionRenderer::create(setup, core::PixelFormat::kBgr8, gpuRendererOptions(cfg));
    if (!r) return r.error();
    g.renderer = std::move(*r);
    auto t = OffscreenTarget::create(setup.display_w_px, setup.display_h_px);
    if (!t) return t.error();
    g.target = std::move(*t);
    g.target->bind();
    return g;
  }

  void collectTiming() {
    const auto& t = renderer->timing();
    if (t.gpu_display_index > last_gpu_index) {
      last_gpu_index = t.gpu_display_index;
      gpu_ms_sum += t.gpu_ms;
      ++gpu_ms_count;
    }
  }
};

// Draws one frame into `out` through the GPU (if `gpu`) or the CPU reference; fills the
// stats' timing.
core::Status drawFrame(const core::StereoFrame& frame, const OfflinePlan& plan, GpuPath* gpu,
                       RgbImage& out, OfflineFrameStats& stats) {
  if (!gpu) {
    const core::TimestampNs t0 = core::Clock::nowNs();
    if (auto st = renderReference(plan.setup, frame, out); !st) return st;
    stats.draw_ms = core::nsToMs(core::Clock::nowNs() - t0);
    return {};
  }
  if (auto st = gpu->renderer->upload(frame); !st) return st;
  gpu->renderer->draw();
  gpu->target->readBack(out);
  gpu->collectTiming();
  stats.upload_ms = gpu->renderer->timing().upload_ms;
  stats.draw_ms = gpu->renderer->timing().draw_ms;
  stats.gpu_ms = gpu->renderer->timing().gpu_ms;
  return {};
}

// Any frame as RGB8 (the reference set is BGR8 from its files).
void toRgbImage(const core::StereoFrame& frame, RgbImage& out) {
  out.resize(frame.width_px, frame.height_px);
  for (int y = 0; y < frame.height_px; ++y)
    for (int x = 0; x < frame.width_px; ++x) {
      double rgb[3];
      framePixelRgb(frame, x, y, rgb);
      std::uint8_t* o = out.at(x, y);
      for (int c = 0; c < 3; ++c) o[c] = static_cast<std::uint8_t>(std::lround(rgb[c]));
    }
}

// The display image as an RGB8 frame, the one layout both share (row-major R G B).
void toFrame(const RgbImage& image, int index, core::StereoFrame& frame) {
  frame.resize(image.width_px, image.height_px, core::PixelFormat::kRgb8);
  std::memcpy(frame.pixels.data(), image.rgb.data(), image.rgb.size());
  frame.sequence = index;
}

// The comparison: the PSNR of `out` against the other set's frame of the same index, printed.
struct Comparison {
  OfflineReference* reference = nullptr;
  double min_psnr_db = 40;
  core::StereoFrame other_frame;
  RgbImage other;

  core::Status compare(int index, const RgbImage& out, OfflineTally& tally, std::ostream& report) {
    if (!reference) return {};
    if (auto st = reference->frame(index, other_frame); !st)
      return core::Error{"compare: " + st.error().message};
    toRgbImage(other_frame, other);
    auto psnr = psnrDb(out, other);
    if (!psnr)
      return core::Error{"compare: " + reference->describe(index) + ": " + psnr.error().message};
    tally.min_psnr_db = std::min(tally.min_psnr_db, *psnr);
    if (*psnr < min_psnr_db) ++tally.below;
    report << "frame " << index << " psnr_db " << *psnr << (*psnr < min_psnr_db ? " BELOW" : "")
           << "\n";
    return {};
  }
};

// Every frame, up to max_frames: read, draw, hand on, compare.
core::Status renderEach(const OfflinePlan& plan, const OfflineRenderOptions& o, GpuPath* gpu,
                        OfflineFrames& frames, OfflineSink& sink, Comparison& comparison,
                        OfflineTally& tally, std::ostream& report) {
  core::StereoFrame frame, display;
  RgbImage out;
  for (; o.max_frames <= 0 || tally.count < o.max_frames; ++tally.count) {
    if (core::stopRequested()) break;
    auto more = frames.next(frame);
    if (!more) return more.error();
    if (!*more) break;
    frame.sequence = tally.count;
    OfflineFrameStats stats;
    stats.index = tally.count;
    if (auto st = drawFrame(frame, plan, gpu, out, stats); !st)
      return core::Error{frames.describe(tally.count) + ": " + st.error().message};
    sink.record(stats);
    toFrame(out, tally.count, display);
    if (auto st = sink.write(tally.count, display); !st) return st;
    if (auto st = comparison.compare(tally.count, out, tally, report); !st) return st;
  }
  return {};
}

}  // namespace

core::Result<OfflineTally> renderOffline(const OfflinePlan& plan, const OfflineRenderOptions& o,
                                         OfflineFrames& frames, OfflineSink& sink,
                                         OfflineReference* compare, std::ostream& report) {
  std::optional<GpuPath> gpu;
  if (!o.reference) {
    auto g = GpuPath::create(o.renderer, plan.setup);
    if (!g) return g.error();
    gpu = std::move(*g);
  }
  Comparison comparison{compare, o.min_psnr_db, {}, {}};
  OfflineTally tally;
  const core::TimestampNs start_ns = core::Clock::nowNs();
  if (auto st = renderEach(plan, o, gpu ? &*gpu : nullptr, frames, sink, comparison, tally, report);
      !st)
    return st.error();
  if (gpu) {
    // The last frame's query is done: readBack waited for the GPU.
    gpu->renderer->pollGpuTiming();
    gpu->collectTiming();
    tally.gpu_ms_sum = gpu->gpu_ms_sum;
    tally.gpu_ms_count = gpu->gpu_ms_count;
  }
  tally.elapsed_s = core::nsToS(core::Clock::nowNs() - start_ns);
  if (tally.count == 0) return core::Error{frames.name() + " holds no frames"};
  tally.truncation = frames.truncation();
  return tally;
}

void writeOfflineSummary(std::ostream& out, const OfflinePlan& plan, const OfflineRenderOptions& o,
                         const OfflineTally& tally, bool compared) {
  out << "rendered " << tally.count << " frames " << plan.setup.display_w_px << "x"
      << plan.setup.display_h_px << " (" << plan.profile.name << ", "
      << (o.reference ? "CPU reference" : "GPU") << ") at " << tally.count / tally.elapsed_s
      << " frames/s\n";
  if (!o.reference) {
    if (tally.gpu_ms_count > 0)
      out << "GPU ms/frame " << tally.gpu_ms_sum / tally.gpu_ms_count << " (timer queries, "
          << tally.gpu_ms_count << " frames)\n";
    else
      out << "GPU ms/frame unavailable (no timer query results)\n";
  }
  if (compared)
    out << "min psnr_db " << tally.min_psnr_db << ", " << tally.below << " frames below "
        << o.min_psnr_db << "\n";
}

}  // namespace periscope::renderer
