// app/src/run/operator_input.h — all of the operator's input: the keys the render loop acts on,
// and emergency-stop inputs that never wait for the render loop.
//
// Keys: the Surface (renderer/surface.h) queues every press, so a press and release inside one
// frame still counts (polling the key state would miss it), whatever the frame rate; the
// render loop hands each frame's presses to applyOperatorKeys(). The HUD reads its own keys
// (H, lens tuning, S; renderer/hud.h); Escape closes the window (renderer/surface.h).
//
// EstopInputs: one thread of its own that calls `on_stop` the moment any stop input arrives,
// which commands the hold through the link directly (RobotLoop::emergencyStop):
//   - the window's stop key (Space), read from the X server over a second connection of this
//     thread's own (X delivers a key to every client that selected it on the window), so a
//     stalled or slow render loop does not delay the stop;
//   - `periscope estop`: a datagram on a local Unix socket (run.estop_socket) — works with
//     the window unfocused, minimised or absent (headless);
//   - a joystick/gamepad button (run.estop_joystick_device, run.estop_joystick_button) read
//     as Linux joystick events (linux/joystick.h): every press is an event on this thread, no
//     window focus needed. (GLFW's own joystick API is polled from the main thread only, which
//     is exactly the frame-rate dependence this avoids.)
// Threads: applyOperatorKeys on the render thread only. EstopInputs owns its thread; on_stop is
// called on it and must be safe from any thread.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>

#include "core/clock.h"
#include "core/result.h"
#include "renderer/surface.h"

namespace periscope::app::run {

class LoopControl;
class RobotLoop;
struct RunConfig;

// The render loop's keys, oldest first: Space emergency stop (only when `space_watched` is
// false: the stop-input thread has already acted on it), E engage/disengage, X release the
// stop, R recentre, Up/Down prediction horizon, P reprojection on/off, Q quit.
void applyOperatorKeys(std::span<const renderer::Key> keys, LoopControl& control,
                       bool space_watched);

enum class EstopSource { kWindowKey, kControlSocket, kJoystick };
const char* estopSourceName(EstopSource s);

struct EstopInputOptions {
  unsigned long x11_window = 0;  // the Surface's X11 window id; 0: no window key watcher
  std::string socket_path;       // "" : no control socket
  std::string joystick_device;   // "" : no joystick
  int joystick_button = 0;
  int realtime_priority = 0;  // SCHED_FIFO of the input thread, 1..99; 0: normal scheduling
};

class EstopInputs {
 public:
  using StopFn = std::function<void(core::TimestampNs event_ns, EstopSource source)>;
  // Errors: the socket path cannot be bound (another run uses it), the joystick device cannot
  // be opened. A window key watcher that cannot connect to the X server is a warning only:
  // the render loop's key events still stop the arm, one frame later.
  static core::Result<std::unique_ptr<EstopInputs>> start(const EstopInputOptions& options,
                                                          StopFn on_stop);
  ~EstopInputs();
  EstopInputs(const EstopInputs&) = delete;
  EstopInputs& operator=(const EstopInputs&) = delete;

  bool watchesWindowKeys() const;  // true: Space is handled here, not by the render loop

 private:
  struct Impl;
  explicit EstopInputs(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The run's stop inputs from [run] (run.estop_*), calling RobotLoop::emergencyStop; with the
// default socket path busy, a warning and the other inputs only. `x11_window`: the surface's
// (0: none).
core::Result<std::unique_ptr<EstopInputs>> startStopInputs(const RunConfig& run,
                                                           unsigned long x11_window,
                                                           RobotLoop& robot_loop);

// The control socket path when run.estop_socket is empty: $XDG_RUNTIME_DIR/periscope-estop.sock,
// else /tmp/periscope-estop-<uid>.sock.
std::string defaultEstopSocketPath();
// `periscope estop`: one datagram to a running `periscope run`. Errors name the path and why.
core::Status sendEstop(const std::string& socket_path);

}  // namespace periscope::app::run
