// renderer/src/hud_panel.cpp — the status panel: ImGui text into the bound framebuffer.
#include "renderer/hud_panel.h"

#include <GL/glew.h>
#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>

namespace periscope::renderer {
namespace {

// ImGui's built-in 13 px font (17 px a line with its spacing), scaled so that the panel is 12
// lines tall whatever its pixel size.
float fontScale(int height_px) {
  return std::max(1.0f, static_cast<float>(height_px) / (12.0f * 17.0f));
}

}  // namespace

core::Result<std::unique_ptr<HudPanel>> HudPanel::create(int width_px, int height_px) {
  if (width_px < 64 || height_px < 64) return core::Error{"HUD panel: needs at least 64x64 px"};
  if (ImGui::GetCurrentContext())
    return core::Error{"HUD panel: an ImGui context already exists (one per process)"};
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;
  io.DisplaySize = ImVec2(static_cast<float>(width_px), static_cast<float>(height_px));
  io.DeltaTime = 1.0f / 60.0f;
  io.FontGlobalScale = fontScale(height_px);
  ImGui::StyleColorsDark();
  if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
    ImGui::DestroyContext();
    return core::Error{"HUD panel: the ImGui OpenGL3 backend did not start"};
  }
  return std::unique_ptr<HudPanel>(new HudPanel(width_px, height_px));  // private constructor
}

HudPanel::~HudPanel() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui::DestroyContext();
}

float HudPanel::glyphHeightPx() const {
  return 13.0f * fontScale(height_px_);
}

void HudPanel::draw(std::span<const std::string_view> lines) {
  glViewport(0, 0, width_px_, height_px_);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_NewFrame();
  ImGui::NewFrame();
  ImGui::SetNextWindowPos({0, 0});
  ImGui::SetNextWindowSize(ImGui::GetIO().DisplaySize);
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("Periscope##panel", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
                   ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing);
  ImGui::PushTextWrapPos(0.0f);  // wrap at the panel's edge
  for (std::string_view line : lines) {
    // An alert (a safety limit unlocked) stays red for as long as it is shown.
    const bool alert = line.starts_with("!! ");
    if (alert) ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 64, 64, 255));
    ImGui::TextWrapped("%.*s", static_cast<int>(line.size()), line.data());
    if (alert) ImGui::PopStyleColor();
  }
  ImGui::PopTextWrapPos();
  ImGui::End();
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

}  // namespace periscope::renderer
