// renderer/src/headless_surface.cpp — the headless Surface: an EGL context drawing into an
// offscreen framebuffer, presented on an emulated display's refresh grid.
#include <GL/glew.h>
#include <spdlog/spdlog.h>

#include "core/clock.h"
#include "renderer/distortion_renderer.h"
#include "renderer/headless_context.h"
#include "renderer/src/surface_backends.h"

namespace periscope::renderer {
namespace {

class HeadlessSurface final : public Surface {
 public:
  HeadlessSurface(std::unique_ptr<HeadlessContext> context, std::unique_ptr<OffscreenTarget> target,
                  const DisplayConfig& d)
      : Surface(d.window_width_px, d.window_height_px, d.refresh_hz,
                "headless " + std::to_string(d.window_width_px) + "x" +
                    std::to_string(d.window_height_px) + " (" + context->description() + ")"),
        context_(std::move(context)),
        target_(std::move(target)),
        vsync_(d.refresh_hz) {}

  SurfaceEvents pollEvents() override { return {}; }
  void beginFrame() override {
    target_->bind();
    glViewport(0, 0, widthPx(), heightPx());
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  void present(FrameTiming& timing) override {
    // Finish the frame, as a swap would have it on the display.
    glFinish();
    timing.swap_ns = core::Clock::nowNs();
    timing.missed_vsync = vsync_.onSwap(timing.swap_ns);
    last_present_ns_ = timing.swap_ns;
  }
  void waitForNextRefresh() override {
    // A fixed grid, as a vsync'd swap waits for.
    if (next_refresh_ns_ == 0) next_refresh_ns_ = last_present_ns_;
    while (next_refresh_ns_ <= core::Clock::nowNs()) next_refresh_ns_ += vsync_.periodNs();
    core::Clock::sleepUntilNs(next_refresh_ns_);
  }
  core::Status readBack(RgbImage& out) override {
    target_->readBack(out);
    return {};
  }
  Window* window() override { return nullptr; }
  unsigned long x11WindowId() const override { return 0; }

 private:
  std::unique_ptr<HeadlessContext> context_;
  std::unique_ptr<OffscreenTarget> target_;
  VsyncMonitor vsync_;
  core::TimestampNs last_present_ns_ = 0;
  core::TimestampNs next_refresh_ns_ = 0;
};

}  // namespace

core::Result<std::unique_ptr<Surface>> openHeadlessSurface(const DisplayConfig& d) {
  auto context = HeadlessContext::create();
  if (!context) return context.error();
  (*context)->makeCurrent();
  if (auto st = loadGlFunctions(); !st) return st.error();
  auto target = OffscreenTarget::create(d.window_width_px, d.window_height_px);
  if (!target) return target.error();
  auto s = std::make_unique<HeadlessSurface>(std::move(*context), std::move(*target), d);
  spdlog::info("display: {}", s->description());
  return std::unique_ptr<Surface>(std::move(s));
}

}  // namespace periscope::renderer
