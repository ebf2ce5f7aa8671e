// tests/test_renderer_window.cpp — the GLFW window under Xvfb: what is on screen after a swap is
// the CPU reference's picture; fullscreen finds its monitor by index and rejects unknown names;
// the window Surface reports every key press in order, and Escape as a close request.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "core/camera_model.h"
#include "renderer/distortion_map.h"
#include "renderer/distortion_renderer.h"
#include "renderer/hud.h"
#include "renderer/surface.h"
#include "renderer/window.h"
#include "renderer_test_support.h"
// Last: it includes Xlib, whose macros (Status, Bool) would rename the project's types.
#include "estop_test_support.h"

namespace periscope::renderer {
namespace {

using test::smallCalibration;

core::StereoFrame checkerFrame() {
  core::StereoFrame f;
  f.resize(320, 120, core::PixelFormat::kBgr8);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 320; ++x) {
      std::uint8_t* p = f.row(y) + 3 * x;
      const bool on = ((x / 10) + (y / 10)) % 2 == 0;
      p[0] = on ? 240 : 10, p[1] = static_cast<std::uint8_t>(y * 2),
      p[2] = static_cast<std::uint8_t>(x % 256);
    }
  return f;
}

// Draws `frame` into the window and checks the screenshot against the CPU reference.
void expectScreenIsReference(Window& w, const HmdProfile& profile) {
  ViewOptions v;
  v.delta_R[0] = v.delta_R[1] = viewRotationFromYawPitchRollDeg(4, 2, 0);
  auto s = makeDistortionSetup(profile, smallCalibration(), v);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const auto frame = checkerFrame();
  auto r = DistortionRenderer::create(*s, frame.format, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  RgbImage screen, cpu;
  for (int i = 0; i < 3; ++i) {  // a few frames: the screenshot is of the latest swap
    w.pollClose();
    w.bindFramebuffer();
    ASSERT_TRUE((*r)->upload(frame).ok());
    (*r)->draw();
    w.swap((*r)->timing());
    EXPECT_GT((*r)->timing().swap_ns, 0);
  }
  ASSERT_TRUE(w.screenshot(screen).ok());
  ASSERT_TRUE(renderReference(*s, frame, cpu).ok());
  auto psnr = psnrDb(screen, cpu);
  ASSERT_TRUE(psnr.ok()) << psnr.error().message;
  EXPECT_GE(*psnr, 40.0);
}

TEST(Window, WindowedScreenshotIsTheExpectedPicture) {
  WindowOptions o;
  o.width_px = 320;
  o.height_px = 180;
  o.vsync = false;
  auto w = Window::open(o);
  ASSERT_TRUE(w.ok()) << w.error().message;
  ASSERT_EQ((*w)->framebufferWidthPx(), 320);
  ASSERT_EQ((*w)->framebufferHeightPx(), 180);
  expectScreenIsReference(**w, withResolution(dk2Profile(), 320, 180));
}

TEST(Window, FullscreenOnMonitorByIndex) {
  auto monitors = Window::listMonitors();
  ASSERT_TRUE(monitors.ok()) << monitors.error().message;
  ASSERT_FALSE(monitors->empty());
  WindowOptions o;
  o.fullscreen = true;
  o.monitor = "0";
  o.vsync = false;
  auto w = Window::open(o);
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_FALSE((*w)->monitorName().empty());
  const int width = (*w)->framebufferWidthPx(), height = (*w)->framebufferHeightPx();
  EXPECT_EQ(width, 1280);  // the fixture's Xvfb screen
  EXPECT_EQ(height, 720);
  expectScreenIsReference(**w, withResolution(flatProfile(), width, height));
}

TEST(Window, HudDrawsCrosshairsAndPanelOverThePicture) {
  WindowOptions o;
  o.width_px = 320;
  o.height_px = 180;
  o.vsync = false;
  auto w = Window::open(o);
  ASSERT_TRUE(w.ok()) << w.error().message;
  const HmdProfile profile = withResolution(dk2Profile(), 320, 180);
  auto s = makeDistortionSetup(profile, smallCalibration(), {});
  ASSERT_TRUE(s.ok());
  auto r = DistortionRenderer::create(*s, core::PixelFormat::kBgr8, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto hud = Hud::create(**w, tuningFrom(profile, {}), true);
  ASSERT_TRUE(hud.ok()) << hud.error().message;
  const std::array<Eigen::Vector2d, 2> centres = {
      lensCenterPx(s->eyes[0].lens).array().round().matrix(),
      (lensCenterPx(s->eyes[1].lens) + Eigen::Vector2d(160, 0)).array().round().matrix()};
  const std::string_view lines[] = {"robot: simulated", "audio: 48 kHz"};
  const auto frame = checkerFrame();
  RgbImage with_hud, without_hud;
  for (bool visible : {true, false}) {
    (*hud)->setVisible(visible);
    for (int i = 0; i < 3; ++i) {
      (*w)->pollClose();
      (*w)->bindFramebuffer();
      ASSERT_TRUE((*r)->upload(frame).ok());
      (*r)->draw();
      (*hud)->draw((*r)->timing(), lines, centres);
      (*w)->swap((*r)->timing());
    }
    ASSERT_TRUE((*w)->screenshot(visible ? with_hud : without_hud).ok());
  }
  for (const auto& c : centres) {
    const int cx = static_cast<int>(c.x()), cy = static_cast<int>(c.y());
    for (int d : {-10, 10}) {  // on both crosshair arms, away from the exact centre
      const std::uint8_t* h = with_hud.at(cx + d, cy);
      const std::uint8_t* v = with_hud.at(cx, cy + d);
      EXPECT_TRUE(h[0] < 60 && h[1] > 200 && h[2] < 60)
          << int(h[0]) << "," << int(h[1]) << "," << int(h[2]);
      EXPECT_TRUE(v[0] < 60 && v[1] > 200 && v[2] < 60);
      const std::uint8_t* n = without_hud.at(cx + d, cy);
      EXPECT_FALSE(n[0] < 60 && n[1] > 200 && n[2] < 60);
    }
  }
  // The status panel, once per eye below its lens centre (the central field, so the two copies
  // fuse), changed the picture there; hidden, the picture is the plain one.
  for (const auto& c : centres) {
    const int cx = static_cast<int>(c.x()), cy = static_cast<int>(c.y());
    long changed = 0;
    for (int y = cy + 40; y < std::min(180, cy + 80); ++y)
      for (int x = cx - 40; x < cx + 40; ++x)
        changed += std::memcmp(with_hud.at(x, y), without_hud.at(x, y), 3) != 0;
    EXPECT_GT(changed, 500) << "no panel below the lens centre at " << cx << "," << cy;
  }
}

TEST(Window, UnknownMonitorNameListsThoseConnected) {
  WindowOptions o;
  o.fullscreen = true;
  o.monitor = "NoSuchHeadset";
  auto w = Window::open(o);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("NoSuchHeadset"), std::string::npos) << w.error().message;
  EXPECT_NE(w.error().message.find("0: "), std::string::npos) << w.error().message;
}

TEST(WindowSurface, ReportsEveryPressInOrderAndEscapeAsClose) {
  DisplayConfig d;
  d.mode = DisplayMode::kWindowed;
  d.window_width_px = 160;
  d.window_height_px = 90;
  d.vsync = false;
  auto made = openSurface(d, "Periscope");  // the name the fake keyboard looks for
  ASSERT_TRUE(made.ok()) << made.error().message;
  Surface& surface = **made;
  ASSERT_NE(surface.window(), nullptr);
  EXPECT_NE(surface.x11WindowId(), 0u);
  EXPECT_EQ(surface.widthPx(), 160);
  EXPECT_EQ(surface.heightPx(), 90);
  FrameTiming timing;
  surface.beginFrame();
  surface.present(timing);
  EXPECT_GT(timing.swap_ns, 0);

  test::FakeKeyboard keyboard;
  ASSERT_TRUE(keyboard.ok());
  ASSERT_TRUE(keyboard.find());
  // Five taps, press and release each, all before the surface polls once.
  const std::vector<KeySym> sent{XK_space, XK_e, XK_Up, XK_q, XK_F5};
  const std::vector<Key> expected{Key::kSpace, Key::kE, Key::kUp, Key::kQ, Key::kOther};
  for (const KeySym k : sent) keyboard.tap(k, core::Clock::nowNs());
  std::vector<Key> got;
  const core::TimestampNs deadline_ns = core::Clock::nowNs() + 10 * core::kNsPerS;
  while (got.size() < expected.size() && core::Clock::nowNs() < deadline_ns) {
    const SurfaceEvents e = surface.pollEvents();
    EXPECT_FALSE(e.close_requested);
    got.insert(got.end(), e.keys.begin(), e.keys.end());
    core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
  }
  EXPECT_EQ(got, expected);
  EXPECT_TRUE(surface.pollEvents().keys.empty());  // each press is reported once

  keyboard.tap(XK_Escape, core::Clock::nowNs());
  bool closed = false;
  const core::TimestampNs close_deadline_ns = core::Clock::nowNs() + 10 * core::kNsPerS;
  while (!closed && core::Clock::nowNs() < close_deadline_ns) {
    closed = surface.pollEvents().close_requested;
    core::Clock::sleepUntilNs(core::Clock::nowNs() + 5 * core::kNsPerMs);
  }
  EXPECT_TRUE(closed);
}

}  // namespace
}  // namespace periscope::renderer
