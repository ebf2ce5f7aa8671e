// app/src/run_config.cpp — binds [run].
#include "app/src/run_config.h"

namespace periscope::app::run {

void bindRunConfig(core::ConfigBinder& b, RunConfig& c) {
  b.retired("camera",
            "camera.source alone names the camera now: for run.camera = \"virtual\" write "
            "camera.source = \"virtual\"; for run.camera = \"source\" drop the key (camera.source "
            "already names the source)");
  b.value("reprojection", c.reprojection,
          "Rotate each displayed frame for the head motion since its capture (toggle: P)");
  b.value("prediction", c.prediction, "Predict the head pose for robot targets and display time");
  b.value("engage_at_start", c.engage_at_start,
          "Engage the arm at start; refused unless robot.mode = sim (a real arm starts held)");
  b.value("pose_loop_hz", c.pose_loop_hz, {10, 2000}, "Head pose sampling and target rate, Hz");
  b.value("virtual_camera_fps_hz", c.virtual_camera_fps_hz, {1, 240},
          "Frame rate of the simulated cell's camera, Hz");
  b.value("virtual_camera_threads", c.virtual_camera_threads, {1, 16},
          "Threads the virtual camera ray-casts with (renderer cpu)");
  b.choice("virtual_camera_renderer", c.virtual_camera_renderer, kVirtualCameraRendererNames,
           "Who draws the simulated cell: gl (OpenGL in its own headless context; the CPU ray "
           "caster if there is none) or cpu (the ray caster, the reference)");
  b.value("virtual_camera_scale", c.virtual_camera_scale, {0.1, 1.0},
          "Virtual camera resolution as a fraction of 640x480 per eye (the ray cast is CPU work)");
  b.value("display_latency_ms", c.display_latency_ms, {0, 50},
          "Swap to photons (scan-out, panel), ms; added to the predicted display time");
  b.value("hud", c.hud, "Show the HUD at start (toggle: H)");
  b.value("seconds", c.seconds, {0, 1e6}, "Stop after this many seconds; 0 = until quit");
  b.value("estop_socket", c.estop_socket,
          "Unix socket `periscope estop` stops the arm through, no window focus needed; empty: "
          "$XDG_RUNTIME_DIR/periscope-estop.sock (skipped with a warning if another run has "
          "it); off: none");
  b.value("estop_joystick_device", c.estop_joystick_device,
          "Joystick whose button stops the arm (e.g. /dev/input/js0), no window focus needed; "
          "empty: none");
  b.value("estop_joystick_button", c.estop_joystick_button, {0, 255},
          "Which button of estop_joystick_device stops the arm (0 = the first)");
  b.value("estop_realtime_priority", c.estop_realtime_priority, {0, 99},
          "SCHED_FIFO priority of the stop-input thread, so a stop acts at once on a busy "
          "machine (0: normal scheduling; without the right it says so once)");
}

}  // namespace periscope::app::run
