// renderer/hud.h — operator overlay drawn over the distorted image (Dear ImGui, GLFW + GL3).
//
// Implemented features:
//  [x] toggled by H (starts hidden unless `visible`)
//  [x] frame-time graph (last 240 frames) and stage times (upload, draw, GPU, missed vsyncs)
//  [x] status lines supplied by the caller (robot, audio, ...); one starting with "!! " is red
//  [x] lens-centre crosshairs, one per eye
//  [x] live tuning keys (lens_tuning.h) and S to ask for the tuning to be saved
// Threads: the window's thread, between the distortion pass and Window::swap(). draw() does
// not allocate once ImGui's buffers have grown to the overlay's size.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <span>
#include <string_view>

#include "core/result.h"
#include "renderer/frame_timing.h"
#include "renderer/lens_tuning.h"
#include "renderer/window.h"

namespace periscope::renderer {

class Hud {
 public:
  // One HUD per window; `window` outlives it.
  static core::Result<std::unique_ptr<Hud>> create(Window& window, const LensTuning& tuning,
                                                   bool visible = false);
  ~Hud();
  Hud(const Hud&) = delete;
  Hud& operator=(const Hud&) = delete;

  // Reads keys, then (if visible) draws the overlay into the bound framebuffer.
  // `lens_centres_px` are on the whole screen (y down), `status_lines` any caller text.
  void draw(const FrameTiming& timing, std::span<const std::string_view> status_lines,
            const std::array<Eigen::Vector2d, 2>& lens_centres_px);

  bool visible() const { return visible_; }
  void setVisible(bool v) { visible_ = v; }
  const LensTuning& tuning() const { return tuning_; }
  // True once after a tuning key changed the tuning (rebuild the mapping) / after S was pressed.
  bool takeTuningChanged() { return std::exchange(tuning_changed_, false); }
  bool takeSaveRequested() { return std::exchange(save_requested_, false); }

 private:
  explicit Hud(Window& window) : window_(window) {}
  Window& window_;
  LensTuning tuning_;
  bool visible_ = false;
  bool tuning_changed_ = false;
  bool save_requested_ = false;
  std::array<float, 240> frame_ms_{};
  std::size_t next_ = 0;
  std::int64_t missed_vsync_count_ = 0;
  core::TimestampNs last_swap_ns_ = 0;
};

}  // namespace periscope::renderer
