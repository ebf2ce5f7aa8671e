// teleop/src/operator_input.cpp — the stop-input thread (X11 key watcher, joystick). The control
// socket is teleop/src/estop_socket.cpp.
#include "teleop/operator_input.h"

#include <fcntl.h>
#include <linux/joystick.h>
#include <poll.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "core/realtime_thread.h"
#include "teleop/src/owned_fd.h"

#if PERISCOPE_WITH_X11
// Xlib last: it defines macros (Status, Bool) that would rename core::Status.
#include <X11/Xlib.h>
#include <X11/keysym.h>
#undef Status
#undef Bool
#endif

namespace periscope::teleop {

const char* estopSourceName(EstopSource s) {
  switch (s) {
    case EstopSource::kWindowKey:
      return "window key";
    case EstopSource::kJoystick:
      return "joystick";
  }
  return "?";
}

struct EstopInputs::Impl {
  EstopInputOptions options;
  StopFn on_stop;
#if PERISCOPE_WITH_X11
  Display* display = nullptr;  // this thread's own X connection
#else
  void* display = nullptr;  // a build without X11 has no connection of its own
#endif
  OwnedFd wake;  // eventfd: the destructor wakes the thread
  OwnedFd joystick;
  std::atomic<bool> stop{false};
  std::thread thread;

  ~Impl() {
#if PERISCOPE_WITH_X11
    if (display) XCloseDisplay(display);
#endif
  }
  void run();
};

EstopInputs::EstopInputs(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

core::Result<std::unique_ptr<EstopInputs>> EstopInputs::start(const EstopInputOptions& options,
                                                              StopFn on_stop) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->on_stop = std::move(on_stop);
  impl->wake = OwnedFd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (impl->wake.get() < 0) return osError("e-stop inputs: eventfd");

  if (!options.joystick_device.empty()) {
    OwnedFd js(::open(options.joystick_device.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
    if (js.get() < 0) return osError("e-stop joystick " + options.joystick_device);
    impl->joystick = std::move(js);
  }
#if PERISCOPE_WITH_X11
  if (options.x11_window != 0) {
    impl->display = XOpenDisplay(nullptr);
    if (!impl->display) {
      spdlog::warn(
          "e-stop: no X connection of its own; Space stops the arm from the render "
          "loop (one frame later)");
    } else {
      // Selecting keys on the window from this connection leaves GLFW's own selection alone.
      XSelectInput(impl->display, static_cast<Window>(options.x11_window), KeyPressMask);
      XFlush(impl->display);
    }
  }
#endif
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<EstopInputs>(new EstopInputs(std::move(impl)));
}

EstopInputs::~EstopInputs() {
  impl_->stop.store(true);
  const std::uint64_t one = 1;
  (void)!::write(impl_->wake.get(), &one, sizeof(one));
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool EstopInputs::watchesWindowKeys() const {
  return impl_->display != nullptr;
}

void EstopInputs::Impl::run() {
  pthread_setname_np(pthread_self(), "estop-inputs");
  // A stop on a busy machine must not wait behind whole scheduler slices.
  if (const auto why = core::requestRealtimePriority(options.realtime_priority); !why.empty()) {
    spdlog::warn(
        "e-stop: no real-time priority for the stop-input thread ({}); running at normal "
        "priority (give the process CAP_SYS_NICE or an rtprio limit, or set "
        "run.estop_realtime_priority = 0)",
        why);
  }
  std::array<pollfd, 3> fds{};
  while (!stop.load()) {
    std::size_t n = 0;
    fds[n++] = {wake.get(), POLLIN, 0};
#if PERISCOPE_WITH_X11
    if (display) fds[n++] = {ConnectionNumber(display), POLLIN, 0};
#endif
    const int js_index = joystick.get() >= 0 ? static_cast<int>(n) : -1;
    if (joystick.get() >= 0) fds[n++] = {joystick.get(), POLLIN, 0};
      // Xlib may already hold events it read while flushing: look before sleeping.
#if PERISCOPE_WITH_X11
    const int ready = display && XPending(display) > 0 ? 1 : ::poll(fds.data(), n, 200);
#else
    const int ready = ::poll(fds.data(), n, 200);
#endif
    if (ready < 0 && errno != EINTR) {
      spdlog::error("e-stop inputs: poll: {}", std::strerror(errno));
      return;
    }
#if PERISCOPE_WITH_X11
    if (display) {
      while (XPending(display) > 0) {
        XEvent ev;
        XNextEvent(display, &ev);
        if (ev.type != KeyPress) continue;
        const core::TimestampNs now = core::Clock::nowNs();
        if (XLookupKeysym(&ev.xkey, 0) == XK_space) on_stop(now, EstopSource::kWindowKey);
      }
    }
#endif
    if (js_index >= 0) {
      const short re = fds[static_cast<std::size_t>(js_index)].revents;
      if (re & POLLIN) {
        js_event e{};
        while (::read(joystick.get(), &e, sizeof(e)) == static_cast<ssize_t>(sizeof(e))) {
          const bool button = (e.type & ~JS_EVENT_INIT) == JS_EVENT_BUTTON;
          if (button && (e.type & JS_EVENT_INIT) == 0 && e.value == 1 &&
              e.number == options.joystick_button) {
            on_stop(core::Clock::nowNs(), EstopSource::kJoystick);
          }
        }
      } else if (re & (POLLHUP | POLLERR)) {
        spdlog::error("e-stop joystick {} went away: only the key and `periscope estop` stop now",
                      options.joystick_device);
        joystick = OwnedFd();
      }
    }
  }
}

}  // namespace periscope::teleop
