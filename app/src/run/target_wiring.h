// app/src/run/target_wiring.h — the display target display.mode names (renderer/display_target.h)
// and what an OpenXR one adds to the run: its head for pose.source = "openxr", its controller
// enable for hold-to-run, and the text about that enable for the HUD and the summary.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "app/src/run/render_loop_parts.h"
#include "app/src/run/run_hooks.h"
#include "core/result.h"
#include "renderer/display_target.h"
#include "teleop/enable_input.h"

namespace periscope::app::run {

class HeadAttachment;

struct WiredTarget {
  WiredTarget();
  WiredTarget(WiredTarget&&) noexcept;
  ~WiredTarget();  // detaches the head locator before the target goes

  std::unique_ptr<renderer::DisplayTarget> target;
  std::unique_ptr<HeadAttachment> head;  // the OpenXR head in the run's locator slot; or null
  // The target tracks the head the pose source reads (pose.source = "openxr"): its own head at
  // display time is the one to show.
  bool head_from_target = false;
  // OpenXR's controller enable as the enable-input thread reads it; empty without one.
  std::function<teleop::ControllerReading()> read_controller;
  // "controller enable: bound to left khr/simple_controller, ..."; empty without OpenXR.
  std::function<std::string()> controller_text;
};

// Errors: the surface or the OpenXR session cannot be had (the message says why), or
// display.mode = "openxr" in a build without OpenXR.
core::Result<WiredTarget> openDisplayTarget(const RenderLoopParts& parts, const RunHooks& hooks);

}  // namespace periscope::app::run
