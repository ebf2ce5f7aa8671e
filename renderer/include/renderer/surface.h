// renderer/surface.h — the display surface a render loop draws to: a window (windowed or
// fullscreen on a named monitor) or headless (EGL surfaceless, an offscreen framebuffer).
//
// The loop's frame on a Surface: pollEvents, beginFrame (framebuffer bound, full viewport,
// cleared black), draw, present (records when the frame left and whether a refresh was
// missed), then waitForNextRefresh. A window paces by vsync in present(); a headless surface
// emulates a display of display.refresh_hz on a fixed grid in waitForNextRefresh().
// The display loop does not draw to a Surface directly but to a DisplayTarget
// (display_target.h), which a Surface and an OpenXR session (xr_target.h) both provide.
//
// Threads: create, use and destroy on one thread (GLFW wants the main thread); the surface's GL
// context is current on it from open() on.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/result.h"
#include "renderer/frame_timing.h"
#include "renderer/image.h"
#include "renderer/renderer_config.h"

namespace periscope::renderer {

class Window;

// The keys a surface reports as presses; every other key is kOther. (The HUD reads its own
// tuning keys from the window.)
enum class Key : std::uint8_t {
  kOther,
  kSpace,
  kEscape,
  kUp,
  kDown,
  kLeft,
  kRight,
  // clang-format off
  kA, kB, kC, kD, kE, kF, kG, kH, kI, kJ, kK, kL, kM,
  kN, kO, kP, kQ, kR, kS, kT, kU, kV, kW, kX, kY, kZ,
  // clang-format on
};

// What happened on the surface since the previous pollEvents().
struct SurfaceEvents {
  bool close_requested = false;  // the window was closed, or Escape pressed
  // Every press, oldest first: a press and release inside one frame still counts.
  std::span<const Key> keys;
};

class Surface {
 public:
  virtual ~Surface() = default;

  // Processes window events (nothing headless). The span stays valid until the next call.
  virtual SurfaceEvents pollEvents() = 0;
  // Binds the surface's framebuffer, sets the viewport to all of it and clears it to black.
  virtual void beginFrame() = 0;
  // Presents the frame and fills timing.swap_ns (core::Clock, when it left) and missed_vsync.
  virtual void present(FrameTiming& timing) = 0;
  // Headless: sleeps until the next refresh of the emulated display after the last present (a
  // late frame waits for the refresh after it, not a whole period more). A vsync'd window has
  // already waited in present().
  virtual void waitForNextRefresh() = 0;
  // The picture last presented, row 0 at the top: the framebuffer read back (headless) or the
  // window as the X server shows it. Errors when a window is not on X11.
  virtual core::Status readBack(RgbImage& out) = 0;

  // The window, for the HUD (renderer/hud.h); nullptr when headless.
  virtual Window* window() = 0;
  // The window's X11 id, for a key watcher of its own (0: headless, or not on X11).
  virtual unsigned long x11WindowId() const = 0;

  int widthPx() const { return width_px_; }
  int heightPx() const { return height_px_; }
  double refreshHz() const { return refresh_hz_; }
  const std::string& description() const { return description_; }  // "window 1280x800", ...

 protected:
  Surface(int width_px, int height_px, double refresh_hz, std::string description)
      : width_px_(width_px),
        height_px_(height_px),
        refresh_hz_(refresh_hz),
        description_(std::move(description)) {}

 private:
  int width_px_, height_px_;
  double refresh_hz_;
  std::string description_;
};

// display.mode "windowed", "fullscreen" (display.monitor) or "headless"; `title` names the
// window. Errors: no display (the message says to use --headless or set DISPLAY), no such
// monitor, no GL 3.3 context, no EGL.
core::Result<std::unique_ptr<Surface>> openSurface(const DisplayConfig& display,
                                                   const std::string& title = "Periscope");

}  // namespace periscope::renderer
