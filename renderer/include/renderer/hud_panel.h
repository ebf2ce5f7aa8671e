// renderer/hud_panel.h — the operator's status text drawn as a panel image of its own (Dear
// ImGui's OpenGL 3 backend, no window and no input), for a headset runtime to composite as a
// quad layer in front of the eyes.
//
// Threads: the thread whose GL context is current at create(); one panel per process (ImGui has
// one context, which the monitor path's Hud uses: the two display paths never run together).
#pragma once

#include <memory>
#include <span>
#include <string_view>

#include "core/result.h"

namespace periscope::renderer {

class HudPanel {
 public:
  // `width_px` x `height_px`: the panel image the text is laid out for (both >= 64).
  static core::Result<std::unique_ptr<HudPanel>> create(int width_px, int height_px);
  ~HudPanel();
  HudPanel(const HudPanel&) = delete;
  HudPanel& operator=(const HudPanel&) = delete;

  // Clears the bound framebuffer's (0, 0, width, height) to transparent and draws a translucent
  // dark panel over all of it with `lines`, one per row, white (one starting with "!! " red). Lines
  // longer than the panel wrap.
  void draw(std::span<const std::string_view> lines);

  int widthPx() const { return width_px_; }
  int heightPx() const { return height_px_; }
  // The font's size, px (ImGui's 13 px font scaled so that 12 lines fill the panel's height):
  // the runtime turns it into an angle through the quad's size.
  float glyphHeightPx() const;

 private:
  HudPanel(int w, int h) : width_px_(w), height_px_(h) {}
  int width_px_;
  int height_px_;
};

}  // namespace periscope::renderer
