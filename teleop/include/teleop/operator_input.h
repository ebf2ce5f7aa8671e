// teleop/operator_input.h — the operator's emergency-stop inputs, which never wait for the render
// loop. (The keys the render loop acts on become commands in app/src/run/input_wiring.h.)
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
// Threads: EstopInputs owns its thread; on_stop is called on it and must be safe from any thread.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::teleop {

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

// The control socket path when run.estop_socket is empty: $XDG_RUNTIME_DIR/periscope-estop.sock,
// else /tmp/periscope-estop-<uid>.sock.
std::string defaultEstopSocketPath();
// `periscope estop`: one datagram to a running `periscope run`. Errors name the path and why.
core::Status sendEstop(const std::string& socket_path);

}  // namespace periscope::teleop
