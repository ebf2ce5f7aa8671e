// app/src/run/run_hooks.h — what a caller of `periscope run` (a test, the experiment runner) sees
// from inside the render loop: a RunControl to steer the run, RunHooks called after each frame.
// Its own header so the render loops need not include run_session.h, which calls them.
#pragma once

#include <functional>

#include "renderer/image.h"
#include "teleop/frame_record.h"
#include "teleop/operator_command.h"
#include "teleop/robot_loop.h"

namespace periscope::app::run {

// What a test (or a script) can do from inside the render loop.
class RunControl {
 public:
  virtual ~RunControl() = default;
  virtual void command(teleop::OperatorCommand c) = 0;
  virtual void quit() = 0;
  virtual void setReprojection(bool on) = 0;
  virtual const teleop::RobotLoopStatus& robotStatus() const = 0;  // as of this frame
};

struct RunHooks {
  // After every frame's present, on the render thread.
  std::function<void(const teleop::FrameRecord&, RunControl&)> on_frame;
  // Every `readback_every` frames (0: never), the displayed image as read back from GL.
  int readback_every = 0;
  std::function<void(const renderer::RgbImage&, const teleop::FrameRecord&)> on_readback;
  // display.mode = "openxr": the HUD panel as read back from its swapchain image each time it
  // is redrawn (5 Hz), before the runtime gets it for the quad layer.
  std::function<void(const renderer::RgbImage&)> on_hud_readback = nullptr;
};

}  // namespace periscope::app::run
