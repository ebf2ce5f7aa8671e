// app/src/run/run_session.h — `periscope run`: builds every part from the configuration, runs the
// motion-to-photon loop on the calling thread until quit, and returns the summary.
//
// Threads (each with one owner, talking through lock-free mailboxes):
//   pose/robot loop (robot_loop.h)    head pose -> predictor -> mapping -> limiter -> link
//   robot link (robotlink)            RAPID client or EGM server thread; the virtual controller
//   feedback loop (feedback_loop.h)   measured flange pose -> camera PoseHistory, robot_state.csv
//   camera (capture or virtual)       newest frame -> FrameMailbox
//   audio (PortAudio callbacks)
//   this thread                       render loop: newest frame, reprojection, draw, HUD, swap
// Nothing on the render thread waits on the network, the camera or the disk.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>

#include "app/src/app_config.h"
#include "app/src/run/run_summary.h"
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

// `tuning_file`: where the HUD's S key saves the live lens tuning (the --config file); none:
// the key only logs that there is nowhere to save.
core::Result<RunSummary> runPeriscope(const AppConfig& config, const RunHooks& hooks = {},
                                      std::optional<std::filesystem::path> tuning_file = {});

}  // namespace periscope::app::run
