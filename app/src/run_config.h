// app/src/run_config.h — the [run] section: how `periscope run` wires the parts together.
#pragma once

#include <string>

#include "core/config.h"

namespace periscope::app::run {

// Who draws the simulated cell: OpenGL in its own headless context, or the CPU ray caster.
enum class VirtualCameraRenderer { kGl, kCpu };
inline constexpr core::EnumNames<VirtualCameraRenderer, 2> kVirtualCameraRendererNames{
    {{"gl", VirtualCameraRenderer::kGl}, {"cpu", VirtualCameraRenderer::kCpu}}};

// The camera is camera.source's, for `run` as for every other command (app/src/camera_registry.h);
// the virtual_camera_* keys shape the simulated cell's camera wherever it is opened.
struct RunConfig {
  bool reprojection = true;      // rotate each frame's mapping for head motion since capture
  bool prediction = true;        // predict the head pose (robot targets and display time)
  bool engage_at_start = false;  // only with robot.mode = sim; a real arm starts held
  double pose_loop_hz = 500;     // head pose sampling and robot target rate
  double virtual_camera_fps_hz = 60;
  int virtual_camera_threads = 1;
  VirtualCameraRenderer virtual_camera_renderer = VirtualCameraRenderer::kGl;
  double virtual_camera_scale = 0.5;  // of the Ovrvision's 640x480 per eye: ray casting is CPU work
  double display_latency_ms = 0;      // swap -> photons (scan-out, panel); added to display time
  bool hud = true;
  double seconds = 0;  // stop after this long; 0 = until quit
  // Stop inputs that need no window focus (teleop/operator_input.h).
  std::string
      estop_socket;  // "": teleop::defaultEstopSocketPath() (skipped with a warning if busy); "off"
  std::string estop_joystick_device;  // e.g. /dev/input/js0; "": none
  int estop_joystick_button = 0;
  int estop_realtime_priority = 30;  // SCHED_FIFO of the stop-input thread; 0: normal
};

void bindRunConfig(core::ConfigBinder& b, RunConfig& c);

}  // namespace periscope::app::run
