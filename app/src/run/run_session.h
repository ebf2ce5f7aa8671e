// app/src/run/run_session.h — `periscope run`: builds every part from the configuration, runs the
// motion-to-photon loop on the calling thread until quit, and returns the summary.
//
// Threads (each with one owner, talking through lock-free mailboxes):
//   pose/robot loop (teleop/robot_loop.h)  head pose -> predictor -> mapping -> limiter -> link
//   robot link (robotlink)                 RAPID client or EGM server thread; virtual controller
//   feedback loop (teleop/feedback_loop.h) flange pose -> camera PoseHistory, robot_state.csv
//   camera (capture or virtual)            newest frame -> FrameMailbox
//   audio (PortAudio callbacks)
//   this thread                            render loop: newest frame, reprojection, draw, HUD, swap
// Nothing on the render thread waits on the network, the camera or the disk.
#pragma once

#include <filesystem>
#include <optional>

#include "app/src/app_config.h"
#include "app/src/run/run_hooks.h"
#include "app/src/run/run_summary.h"

namespace periscope::app::run {

// `tuning_file`: where the HUD's S key saves the live lens tuning (the --config file); none:
// the key only logs that there is nowhere to save.
core::Result<RunSummary> runPeriscope(const AppConfig& config, const RunHooks& hooks = {},
                                      std::optional<std::filesystem::path> tuning_file = {});

}  // namespace periscope::app::run
