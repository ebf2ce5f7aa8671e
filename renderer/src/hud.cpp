// renderer/src/hud.cpp — the ImGui overlay: timing graph, status lines, crosshairs, tuning keys.
#include "renderer/hud.h"

#include <GL/glew.h>
// glew.h before GLFW and the ImGui backends.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>

namespace periscope::renderer {
namespace {

struct KeyBinding {
  int glfw_key;
  TuningKey action;
};
constexpr std::array<KeyBinding, 8> kTuningKeys = {{
    {GLFW_KEY_LEFT_BRACKET, TuningKey::kSeparationDown},
    {GLFW_KEY_RIGHT_BRACKET, TuningKey::kSeparationUp},
    {GLFW_KEY_MINUS, TuningKey::kWarpDown},
    {GLFW_KEY_EQUAL, TuningKey::kWarpUp},
    {GLFW_KEY_COMMA, TuningKey::kLeftAlignDown},
    {GLFW_KEY_PERIOD, TuningKey::kLeftAlignUp},
    {GLFW_KEY_SEMICOLON, TuningKey::kRightAlignDown},
    {GLFW_KEY_APOSTROPHE, TuningKey::kRightAlignUp},
}};

// Edge detection on polled key state: true on the frame a key goes down.
bool pressed(GLFWwindow* w, int key) {
  static std::array<bool, GLFW_KEY_LAST + 1> down{};
  const bool now = glfwGetKey(w, key) == GLFW_PRESS;
  const bool edge = now && !down[static_cast<std::size_t>(key)];
  down[static_cast<std::size_t>(key)] = now;
  return edge;
}

}  // namespace

core::Result<std::unique_ptr<Hud>> Hud::create(Window& window, const LensTuning& tuning,
                                               bool visible) {
  if (ImGui::GetCurrentContext())
    return core::Error{"HUD: one already exists (ImGui has one context per process)"};
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the binary
  ImGui::StyleColorsDark();
  ImGui::GetStyle().AntiAliasedLines = false;  // crosshairs land on whole pixels
  if (!ImGui_ImplGlfw_InitForOpenGL(window.glfwHandle(), false) ||
      !ImGui_ImplOpenGL3_Init("#version 330 core")) {
    ImGui::DestroyContext();
    return core::Error{"HUD: the ImGui GLFW/OpenGL3 backends did not start"};
  }
  std::unique_ptr<Hud> hud(new Hud(window));  // private constructor
  hud->tuning_ = tuning;
  hud->visible_ = visible;
  return hud;
}

Hud::~Hud() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

void Hud::draw(const FrameTiming& timing, std::span<const std::string_view> status_lines,
               const std::array<Eigen::Vector2d, 2>& lens_centres_px) {
  GLFWwindow* w = window_.glfwHandle();
  if (pressed(w, GLFW_KEY_H)) visible_ = !visible_;
  if (pressed(w, GLFW_KEY_S)) save_requested_ = true;
  for (const auto& k : kTuningKeys) {
    if (pressed(w, k.glfw_key)) {
      applyTuningKey(tuning_, k.action);
      tuning_changed_ = true;
    }
  }
  if (last_swap_ns_ != 0 && timing.swap_ns > last_swap_ns_) {
    frame_ms_[next_] = static_cast<float>(core::nsToMs(timing.swap_ns - last_swap_ns_));
    next_ = (next_ + 1) % frame_ms_.size();
  }
  last_swap_ns_ = timing.swap_ns;
  if (timing.missed_vsync) ++missed_vsync_count_;
  if (!visible_) return;

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  ImDrawList* overlay = ImGui::GetForegroundDrawList();
  const ImU32 green = IM_COL32(0, 255, 0, 255);
  for (const auto& c : lens_centres_px) {
    // AddLine adds half a pixel itself: whole-pixel coordinates land on pixel centres.
    const float x = static_cast<float>(c.x()), y = static_cast<float>(c.y());
    overlay->AddLine({x - 20, y}, {x + 21, y}, green);
    overlay->AddLine({x, y - 20}, {x, y + 21}, green);
  }
  // One copy per eye, just below each lens centre and no wider than 60 % of the eye: the same
  // text at the same place in both eyes fuses into one panel in the central field, readable
  // without looking into the lens periphery, yet clear of the line of sight. The text scales
  // with the display height (1080 px: ImGui's 13 px font).
  const float eye_w = static_cast<float>(window_.framebufferWidthPx()) / 2.0f;
  const float display_h = static_cast<float>(window_.framebufferHeightPx());
  const float scale = std::clamp(display_h / 1080.0f, 0.75f, 2.5f);
  ImGui::GetIO().FontGlobalScale = scale;
  const float wrap_px = 0.6f * eye_w;
  const float newest = frame_ms_[(next_ + frame_ms_.size() - 1) % frame_ms_.size()];
  for (std::size_t eye = 0; eye < lens_centres_px.size(); ++eye) {
    const auto& c = lens_centres_px[eye];
    ImGui::SetNextWindowBgAlpha(0.6f);
    ImGui::Begin(eye == 0 ? "Periscope##left" : "Periscope##right", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                     ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoFocusOnAppearing);
    // Centred under the lens centre, lifted where it would run off the bottom (its size is the
    // one ImGui fitted to the previous frame's text).
    const float top = std::min(static_cast<float>(c.y()) + 0.12f * display_h,
                               display_h - ImGui::GetWindowHeight() - 4.0f);
    ImGui::SetWindowPos({static_cast<float>(c.x()) - 0.5f * ImGui::GetWindowWidth(),
                         std::max(static_cast<float>(c.y()) + 24.0f * scale, top)});
    ImGui::PushTextWrapPos(wrap_px);
    ImGui::Text("frame %.2f ms", static_cast<double>(newest));
    ImGui::PlotLines("##frame_ms", frame_ms_.data(), static_cast<int>(frame_ms_.size()),
                     static_cast<int>(next_), nullptr, 0.0f, 40.0f,
                     ImVec2(240 * scale, 50 * scale));
    if (timing.gpu_ms >= 0) {
      ImGui::Text("upload %.2f  draw %.2f  gpu %.2f ms  missed vsync %lld", timing.upload_ms,
                  timing.draw_ms, timing.gpu_ms, static_cast<long long>(missed_vsync_count_));
    } else {
      ImGui::Text("upload %.2f  draw %.2f ms  gpu n/a  missed vsync %lld", timing.upload_ms,
                  timing.draw_ms, static_cast<long long>(missed_vsync_count_));
    }
    for (std::string_view line : status_lines) {
      // An alert (a safety limit unlocked) stays red for as long as it is shown.
      const bool alert = line.starts_with("!! ");
      if (alert) ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 64, 64, 255));
      ImGui::TextWrapped("%.*s", static_cast<int>(line.size()), line.data());
      if (alert) ImGui::PopStyleColor();
    }
    ImGui::Text("lens sep %.1f mm  warp %.1f mm  align L %.1f R %.1f deg",
                tuning_.lens_separation_m * 1e3, tuning_.warp_scale_m * 1e3,
                tuning_.alignment_deg[0], tuning_.alignment_deg[1]);
    ImGui::TextUnformatted("H hide  [ ] sep  - = warp  , . ; ' align  S save");
    ImGui::PopTextWrapPos();
    ImGui::End();
  }
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

}  // namespace periscope::renderer
