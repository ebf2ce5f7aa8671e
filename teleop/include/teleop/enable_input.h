// teleop/enable_input.h — the hold-to-run enable inputs that never wait for the render loop.
//
// EnableInputs: one thread of its own that calls `on_change(source, held, event_ns)` the moment
// an enable input is pressed or released, which the run hands to RobotLoop::setEnable() (on this
// thread: a release commands the hold through the link before it returns, as an e-stop does):
//   - the window's enable key (E), read from the X server over a second connection of this
//     thread's own, with key presses and releases selected on the window and the server's
//     detectable auto-repeat on (a held key sends no fake releases); losing the keyboard focus
//     counts as a release (X sends the release to whichever window has the focus then);
//   - a joystick/gamepad button (safety.enable_joystick_device, safety.enable_joystick_button)
//     read as Linux joystick events: press holds, release (or the device going away) releases;
//     the button's initial-state event is ignored, so a button stuck down at start engages
//     nothing;
//   - an OpenXR controller's enable action (trigger or squeeze, renderer/xr_display.h), sampled
//     every `controller_period_ms` (1 ms) through `read_controller` on this thread, so a release
//     reaches the link within about a millisecond at any frame rate. Held while either hand's
//     is pressed; each hand's press counts only after that hand was seen released: after a
//     reading of kUnavailable (session not focused, controller inactive or gone, any error),
//     which releases that hand at once, a trigger still down engages nothing until it is let go
//     and pressed again (as the joystick's initial state).
// Threads: EnableInputs owns its thread; on_change is called on it and must be safe from any
// thread. The destructor joins the thread without calling on_change.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::teleop {

// Each enable input is one bit of RobotLoop's held set: the enable is held while any is.
enum class EnableSource : unsigned { kWindowKey = 1, kJoystick = 2, kController = 4, kCommand = 8 };
const char* enableSourceName(EnableSource s);

// One reading of a controller's enable, per hand (the display's, mapped; kUnavailable: nobody
// can be said to hold it).
enum class ControllerEnable { kUnavailable, kReleased, kPressed };
using ControllerReading = std::array<ControllerEnable, 2>;  // left, right

struct EnableInputOptions {
  unsigned long x11_window = 0;  // the Surface's X11 window id; 0: no enable key watcher
  std::string joystick_device;   // "" : no joystick enable
  int joystick_button = 0;
  int realtime_priority = 0;  // SCHED_FIFO of the input thread, 1..99; 0: normal scheduling
  // The controller enable, read on this thread every controller_period_ms; empty: none. It must
  // stay callable until the EnableInputs is destroyed.
  std::function<ControllerReading()> read_controller;
  double controller_period_ms = 1.0;
};

class EnableInputs {
 public:
  using ChangeFn = std::function<void(EnableSource source, bool held, core::TimestampNs event_ns)>;
  // Errors: the joystick device cannot be opened. A key watcher that cannot connect to the X
  // server is a warning only (watchesWindowKey() is then false: no key enables the arm).
  static core::Result<std::unique_ptr<EnableInputs>> start(const EnableInputOptions& options,
                                                           ChangeFn on_change);
  ~EnableInputs();
  EnableInputs(const EnableInputs&) = delete;
  EnableInputs& operator=(const EnableInputs&) = delete;

  bool watchesWindowKey() const;
  bool readsController() const;  // options.read_controller was given

 private:
  struct Impl;
  explicit EnableInputs(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::teleop
