// tests/estop_test_support.h — stop-path measurement helpers shared by the e-stop tests and
// bench_safety: a fake keyboard on the run's X window, and the hold times on the wire.
// Include it after every project header: Xlib's macros (Status, Bool) would rename their types.
#pragma once

#include <X11/Xlib.h>
#include <X11/keysym.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/clock.h"

namespace periscope::test {

// The test's own X connection: finds the run's window and sends it key events the way the
// X server delivers a real key (to every client that selected keys on the window).
class FakeKeyboard {
 public:
  FakeKeyboard() : d_(XOpenDisplay(nullptr)) {}
  ~FakeKeyboard() {
    if (d_) XCloseDisplay(d_);
  }
  bool ok() const { return d_ != nullptr; }
  // The newest top-level window named `title` (the run's window, or its OpenXR mirror).
  bool find(const std::string& title = "Periscope") {
    ::Window root_ret, parent;
    ::Window* kids = nullptr;
    unsigned n = 0;
    if (!XQueryTree(d_, DefaultRootWindow(d_), &root_ret, &parent, &kids, &n)) return false;
    for (unsigned i = 0; i < n; ++i) {
      char* name = nullptr;
      if (XFetchName(d_, kids[i], &name) && name) {
        if (std::string(name) == title) window_ = kids[i];
        XFree(name);
      }
    }
    if (kids) XFree(kids);
    return window_ != 0;
  }
  void tap(KeySym sym, core::TimestampNs now_ns) {
    press(sym, now_ns);
    release(sym, now_ns);
  }
  // One key event each, as a held key gives (a press, later its release).
  void press(KeySym sym, core::TimestampNs now_ns) { send(KeyPress, KeyPressMask, sym, now_ns); }
  void release(KeySym sym, core::TimestampNs now_ns) {
    send(KeyRelease, KeyReleaseMask, sym, now_ns);
  }

 private:
  void send(int type, long mask, KeySym sym, core::TimestampNs now_ns) {
    XEvent e{};
    e.xkey.type = type;
    e.xkey.display = d_;
    e.xkey.window = window_;
    e.xkey.root = DefaultRootWindow(d_);
    e.xkey.time = static_cast<Time>(now_ns / core::kNsPerMs);  // X time is monotonic ms
    e.xkey.x = e.xkey.y = 10;
    e.xkey.same_screen = 1;
    e.xkey.keycode = XKeysymToKeycode(d_, sym);
    XSendEvent(d_, window_, 1, mask, &e);
    XFlush(d_);
  }

  Display* d_;
  ::Window window_ = 0;
};

// Every command's send time from a run's commands.csv, sorted.
inline std::vector<core::TimestampNs> commandSendTimes(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header: seq_index,send_ns,...
  std::vector<core::TimestampNs> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string seq, send;
    std::getline(ss, seq, ',');
    std::getline(ss, send, ',');
    out.push_back(std::stoll(send));
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace periscope::test
