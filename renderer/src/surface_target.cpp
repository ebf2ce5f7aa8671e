// renderer/src/surface_target.cpp — a window or headless surface as the display loop's target:
// the headset profile drawn at the surface's size, its display clock, and (windows only) the
// HUD with live lens tuning.
#include <spdlog/spdlog.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "renderer/display_clock.h"
#include "renderer/display_target.h"
#include "renderer/distortion_map.h"
#include "renderer/hud.h"
#include "renderer/lens_tuning.h"

namespace periscope::renderer {

namespace {

class SurfaceTarget final : public DisplayTarget {
 public:
  SurfaceTarget(const SurfaceTargetOptions& o, const core::StereoCalibration& calibration,
                std::unique_ptr<Surface> surface, HmdProfile profile, DistortionSetup setup)
      : options_(o),
        calibration_(calibration),
        surface_(std::move(surface)),
        profile_(std::move(profile)),
        clock_(surface_->refreshHz(), o.display_latency_ns),
        alignment_deg_(o.renderer.alignment_deg),
        drawer_(std::move(setup), gpuRendererOptions(o.renderer), calibration) {
    view_.alignment_deg = o.renderer.alignment_deg;
    view_.edge_fade_px = o.renderer.edge_fade_px;
    lens_centres_px_ = lensCentres(drawer_.setup());
  }

  core::Status makeHud() {
    Window* window = surface_->window();
    if (!window) return {};
    LensTuning tuning;
    tuning.lens_separation_m = profile_.lens_separation_m;
    tuning.alignment_deg = options_.renderer.alignment_deg;
    auto h = Hud::create(*window, tuning, options_.hud);
    if (!h) return h.error();
    hud_ = std::move(*h);
    return {};
  }

  TargetEvents pollEvents() override {
    const SurfaceEvents e = surface_->pollEvents();
    TargetEvents out;
    out.state = e.close_requested ? TargetState::kEnd : TargetState::kFrame;
    out.keys = e.keys;
    takeHudRequests();
    return out;
  }

  core::Status beginFrame(TargetFrame& frame) override {
    frame = TargetFrame{};
    frame.begun_ns = core::Clock::nowNs();
    frame.predicted_display_ns = clock_.predictDisplayNs(frame.begun_ns);
    surface_->beginFrame();
    return {};
  }

  FrameDrawer& drawer() override { return drawer_; }
  bool canUpload() const override { return true; }

  void setHud(std::span<const std::string_view> lines) override {
    hud_lines_.assign(lines.begin(), lines.end());
  }

  void drawEyes(const TargetFrame&, const Eigen::Matrix3d& delta_R) override {
    drawer_.draw({delta_R, delta_R}, alignment_deg_);
  }

  bool endFrame(const TargetFrame&, FrameTiming& timing, RgbImage* readback) override {
    if (hud_) hud_->draw(timing, hud_lines_, lens_centres_px_);
    surface_->present(timing);
    clock_.onPresent(timing.swap_ns);
    return readback && surface_->readBack(*readback).ok();
  }

  void waitForNextRefresh() override { surface_->waitForNextRefresh(); }
  std::string statusLine() const override { return ""; }
  core::DurationNs displayLatencyNs() const override { return clock_.displayLatencyNs(); }
  unsigned long x11WindowId() const override { return surface_->x11WindowId(); }
  std::string description() const override { return surface_->description(); }

 private:
  static std::array<Eigen::Vector2d, 2> lensCentres(const DistortionSetup& setup) {
    std::array<Eigen::Vector2d, 2> c;
    for (std::size_t e = 0; e < 2; ++e) {
      const EyeLens& lens = setup.eyes[e].lens;
      c[e] = lensCenterPx(lens) + Eigen::Vector2d(lens.viewport_x0_px, 0);
    }
    return c;
  }

  // The HUD's S key (save the lens tuning) and tuning keys (rebuild the mapping; the GPU pass
  // follows with the next frame).
  void takeHudRequests() {
    if (!hud_) return;
    if (hud_->takeSaveRequested()) saveTuningRequested();
    if (!hud_->takeTuningChanged()) return;
    const HmdProfile tuned = tunedProfile(profile_, hud_->tuning());
    ViewOptions tuned_view = view_;
    tuned_view.alignment_deg = hud_->tuning().alignment_deg;
    alignment_deg_ = hud_->tuning().alignment_deg;
    if (auto s = makeDistortionSetup(tuned, calibration_, tuned_view)) {
      drawer_.replaceSetup(*s);
    } else {
      spdlog::warn("lens tuning rejected: {}", s.error().message);
    }
  }

  void saveTuningRequested() const {
    if (!options_.tuning_file) {
      spdlog::warn("lens tuning not saved: start with --config FILE to have S save it there");
    } else if (auto st = saveTuning(*options_.tuning_file, hud_->tuning()); !st) {
      spdlog::error("lens tuning not saved: {}", st.error().message);
    } else {
      spdlog::info("lens tuning saved to {}", options_.tuning_file->string());
    }
  }

  SurfaceTargetOptions options_;
  const core::StereoCalibration& calibration_;
  std::unique_ptr<Surface> surface_;
  HmdProfile profile_;  // at the surface's resolution
  ViewOptions view_;
  DisplayClock clock_;
  std::array<double, 2> alignment_deg_;
  FrameDrawer drawer_;
  std::unique_ptr<Hud> hud_;  // null when headless
  std::array<Eigen::Vector2d, 2> lens_centres_px_;
  std::vector<std::string_view> hud_lines_;
};

}  // namespace

core::Result<std::unique_ptr<DisplayTarget>> openSurfaceTarget(
    const SurfaceTargetOptions& options, const core::StereoCalibration& calibration) {
  auto surface = openSurface(options.display, options.title);
  if (!surface) return surface.error();
  auto profile = resolveHmdProfile(options.hmd);
  if (!profile) return profile.error();
  HmdProfile sized = withResolution(*profile, (*surface)->widthPx(), (*surface)->heightPx());
  ViewOptions view;
  view.alignment_deg = options.renderer.alignment_deg;
  view.edge_fade_px = options.renderer.edge_fade_px;
  auto setup = makeDistortionSetup(sized, calibration, view);
  if (!setup) return setup.error();
  auto target = std::make_unique<SurfaceTarget>(options, calibration, std::move(*surface),
                                                std::move(sized), std::move(*setup));
  if (auto st = target->makeHud(); !st) return st.error();
  return std::unique_ptr<DisplayTarget>(std::move(target));
}

}  // namespace periscope::renderer
