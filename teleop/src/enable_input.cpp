// teleop/src/enable_input.cpp — the enable-input thread (X11 enable key, joystick button, the
// OpenXR controller's enable polled at 1 kHz).
#include "teleop/enable_input.h"

#include <fcntl.h>
#include <linux/joystick.h>
#include <poll.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <thread>

#include "core/realtime_thread.h"
#include "teleop/src/owned_fd.h"

#if PERISCOPE_WITH_X11
// Xlib last: it defines macros (Status, Bool) that would rename core::Status.
#include <X11/XKBlib.h>
#include <X11/Xlib.h>
#include <X11/keysym.h>
#undef Status
#undef Bool
#endif

namespace periscope::teleop {

const char* enableSourceName(EnableSource s) {
  switch (s) {
    case EnableSource::kWindowKey:
      return "enable key";
    case EnableSource::kJoystick:
      return "joystick enable";
    case EnableSource::kController:
      return "controller enable";
    case EnableSource::kCommand:
      return "enable command";
  }
  return "?";
}

struct EnableInputs::Impl {
  EnableInputOptions options;
  ChangeFn on_change;
#if PERISCOPE_WITH_X11
  Display* display = nullptr;  // this thread's own X connection
#else
  void* display = nullptr;
#endif
  OwnedFd wake;  // eventfd: the destructor wakes the thread
  OwnedFd joystick;
  bool key_held = false;                   // this thread only
  bool joystick_held = false;              // this thread only
  bool controller_held = false;            // this thread only
  std::array<bool, 2> controller_armed{};  // per hand: seen released since unavailable
  core::TimestampNs next_controller_ns = 0;
  std::atomic<bool> stop{false};
  std::thread thread;

  ~Impl() {
#if PERISCOPE_WITH_X11
    if (display) XCloseDisplay(display);
#endif
  }
  void run();
  void readKeys();
  void readJoystick(short revents);
  void setKey(bool held);
  void setJoystick(bool held);
  void readController();
  bool pollOnce();  // false: poll failed, the thread ends
  timespec pollTimeout() const;
  bool connectX();
};

EnableInputs::EnableInputs(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

bool EnableInputs::Impl::connectX() {
#if PERISCOPE_WITH_X11
  display = XOpenDisplay(nullptr);
  if (!display) return false;
  // Without this the server sends a release before each auto-repeated press of a held key,
  // which would drop the enable every repeat (about 30 times a second).
  int supported = 0;
  XkbSetDetectableAutoRepeat(display, 1, &supported);
  if (!supported) {
    spdlog::warn("enable: the X server has no detectable auto-repeat; holding E is refused");
    XCloseDisplay(display);
    display = nullptr;
    return false;
  }
  XSelectInput(display, static_cast<Window>(options.x11_window),
               KeyPressMask | KeyReleaseMask | FocusChangeMask);
  XFlush(display);
  return true;
#else
  return false;
#endif
}

core::Result<std::unique_ptr<EnableInputs>> EnableInputs::start(const EnableInputOptions& options,
                                                                ChangeFn on_change) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->on_change = std::move(on_change);
  impl->wake = OwnedFd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (impl->wake.get() < 0)
    return core::Error{std::string("enable inputs: eventfd: ") + std::strerror(errno)};
  if (!options.joystick_device.empty()) {
    OwnedFd js(::open(options.joystick_device.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
    if (js.get() < 0)
      return core::Error{"safety.enable_joystick_device " + options.joystick_device + ": " +
                         std::strerror(errno)};
    impl->joystick = std::move(js);
  }
  if (options.x11_window != 0 && !impl->connectX())
    spdlog::warn("enable: no X connection of its own; the E key cannot hold the enable");
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<EnableInputs>(new EnableInputs(std::move(impl)));
}

EnableInputs::~EnableInputs() {
  impl_->stop.store(true);
  const std::uint64_t one = 1;
  (void)!::write(impl_->wake.get(), &one, sizeof(one));
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool EnableInputs::watchesWindowKey() const {
  return impl_->display != nullptr;
}

bool EnableInputs::readsController() const {
  return static_cast<bool>(impl_->options.read_controller);
}

void EnableInputs::Impl::setKey(bool held) {
  if (held == key_held) return;
  key_held = held;
  on_change(EnableSource::kWindowKey, held, core::Clock::nowNs());
}

void EnableInputs::Impl::setJoystick(bool held) {
  if (held == joystick_held) return;
  joystick_held = held;
  on_change(EnableSource::kJoystick, held, core::Clock::nowNs());
}

// Due every controller_period_ms. A hand's press holds only once that hand was seen released: a
// trigger held through a focus loss (or down when the controller appears) engages nothing.
void EnableInputs::Impl::readController() {
  const core::TimestampNs now_ns = core::Clock::nowNs();
  if (now_ns < next_controller_ns) return;
  const auto period_ns = static_cast<core::DurationNs>(options.controller_period_ms * 1e6);
  next_controller_ns += period_ns;
  if (next_controller_ns <= now_ns) next_controller_ns = now_ns + period_ns;  // never a burst
  const ControllerReading reading = options.read_controller();
  bool held = false;
  for (std::size_t i = 0; i < reading.size(); ++i) {
    if (reading[i] == ControllerEnable::kUnavailable) controller_armed[i] = false;
    if (reading[i] == ControllerEnable::kReleased) controller_armed[i] = true;
    held = held || (reading[i] == ControllerEnable::kPressed && controller_armed[i]);
  }
  if (held == controller_held) return;
  controller_held = held;
  on_change(EnableSource::kController, held, core::Clock::nowNs());
}

// Until the next controller reading (200 ms without a controller: only the wake-up matters).
timespec EnableInputs::Impl::pollTimeout() const {
  core::DurationNs wait_ns = 200 * core::kNsPerMs;
  if (options.read_controller)
    wait_ns = std::clamp<core::DurationNs>(next_controller_ns - core::Clock::nowNs(), 0, wait_ns);
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wait_ns / core::kNsPerS);
  ts.tv_nsec = static_cast<long>(wait_ns % core::kNsPerS);
  return ts;
}

void EnableInputs::Impl::readKeys() {
#if PERISCOPE_WITH_X11
  while (display && XPending(display) > 0) {
    XEvent ev;
    XNextEvent(display, &ev);
    if (ev.type == FocusOut) {
      setKey(false);  // the release would go to another window
    } else if ((ev.type == KeyPress || ev.type == KeyRelease) &&
               XLookupKeysym(&ev.xkey, 0) == XK_e) {
      setKey(ev.type == KeyPress);
    }
  }
#endif
}

void EnableInputs::Impl::readJoystick(short revents) {
  if (revents & POLLIN) {
    js_event e{};
    while (::read(joystick.get(), &e, sizeof(e)) == static_cast<ssize_t>(sizeof(e))) {
      // The initial-state events say how the button is, not that anyone pressed it.
      if (e.type == JS_EVENT_BUTTON && e.number == options.joystick_button) setJoystick(e.value);
    }
  } else if (revents & (POLLHUP | POLLERR)) {
    spdlog::error("enable joystick {} went away: its enable is released", options.joystick_device);
    setJoystick(false);
    joystick = OwnedFd();
  }
}

void EnableInputs::Impl::run() {
  pthread_setname_np(pthread_self(), "enable-inputs");
  // A release on a busy machine must not wait behind whole scheduler slices.
  if (const auto why = core::requestRealtimePriority(options.realtime_priority); !why.empty())
    spdlog::warn("enable: no real-time priority for the enable-input thread ({}); normal", why);
  while (!stop.load()) {
    if (!pollOnce()) return;
  }
}

bool EnableInputs::Impl::pollOnce() {
  std::array<pollfd, 3> fds{};
  std::size_t n = 0;
  fds[n++] = {wake.get(), POLLIN, 0};
#if PERISCOPE_WITH_X11
  if (display) fds[n++] = {ConnectionNumber(display), POLLIN, 0};
  const bool pending = display && XPending(display) > 0;
#else
  const bool pending = false;
#endif
  const int js_index = joystick.get() >= 0 ? static_cast<int>(n) : -1;
  if (joystick.get() >= 0) fds[n++] = {joystick.get(), POLLIN, 0};
  // Xlib may already hold events it read while flushing: look before sleeping.
  const timespec timeout = pollTimeout();
  const int ready = pending ? 1 : ::ppoll(fds.data(), n, &timeout, nullptr);
  if (ready < 0 && errno != EINTR) {
    spdlog::error("enable inputs: poll: {}", std::strerror(errno));
    return false;
  }
  readKeys();
  if (js_index >= 0) readJoystick(fds[static_cast<std::size_t>(js_index)].revents);
  if (options.read_controller) readController();
  return true;
}

}  // namespace periscope::teleop
