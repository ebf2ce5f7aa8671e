// teleop/estop_socket.h — `periscope estop`'s way to a running run: a Unix datagram socket in a
// directory only this user can write, answered with an acknowledgement once the hold is commanded.
//
// Where: run.estop_socket, else defaultEstopSocketPath(): $XDG_RUNTIME_DIR/periscope-estop.sock
// (the login session's private directory), else <TMPDIR or /tmp>/periscope-estop-<uid>/estop.sock
// in a 0700 directory the run creates. Before binding, the run refuses (an error, not a
// warning) a directory or socket file owned by another user, a directory others may write
// without the sticky bit, a path that is not a socket, and a socket another run answers on; the
// socket itself is made 0600. So a second local user can neither take the stop away (squat the
// path) nor send to it.
//
// Protocol: any datagram is a stop (no parsing stands between a request and the hold). The run
// answers each datagram whose sender has an address (sendEstop() binds one) with
// "held <realtime_ns> <pid>\n" after on_stop has returned, i.e. after the hold was handed to the
// controller link (teleop::RobotLoop::emergencyStop: no target can follow it).
//
// Threads: EstopSocket owns one thread (SCHED_FIFO when allowed); on_stop is called on it and
// must be safe from any thread. sendEstop() blocks its caller for at most timeout_ms.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::teleop {

// The socket path when run.estop_socket is empty (see the top of this file). Reads the
// environment only; creates nothing.
std::string defaultEstopSocketPath();

// Creates `dir` (mode 0700) if missing, then checks it is a directory (not a symlink) owned by
// this user with no group or other permissions. Errors name the directory, its owner and mode.
core::Status preparePrivateDirectory(const std::string& dir);

class EstopSocket {
 public:
  using StopFn = std::function<void(core::TimestampNs event_ns)>;
  // `prepare_directory`: create and check the socket's parent as a private directory (the
  // default path's fallback outside $XDG_RUNTIME_DIR). Errors: see the top of this file; each
  // names the path and, for a stranger's file, its owner.
  static core::Result<std::unique_ptr<EstopSocket>> start(const std::string& path,
                                                          bool prepare_directory,
                                                          int realtime_priority, StopFn on_stop);
  ~EstopSocket();  // joins the thread, removes the socket file
  EstopSocket(const EstopSocket&) = delete;
  EstopSocket& operator=(const EstopSocket&) = delete;

  const std::string& path() const;
  std::uint64_t acknowledged() const;  // answers sent (any thread)

 private:
  struct Impl;
  explicit EstopSocket(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// What a run answered.
struct EstopAck {
  std::int64_t held_realtime_ns = 0;  // CLOCK_REALTIME when the hold was commanded
  long pid = 0;                       // the run's process id
};

// `periscope estop`: one datagram to the socket at `path`, then waits up to `timeout_ms` for the
// run's answer. Errors (nothing listens, no answer in time, a malformed answer) all start with
// "no run answered within <timeout_ms> ms" and name the path.
core::Result<EstopAck> sendEstop(const std::string& path, int timeout_ms = 200);

// "2026-12-25 03:10:00.123 UTC" (local time and zone) for an acknowledgement's time.
std::string formatRealtimeNs(std::int64_t realtime_ns);

}  // namespace periscope::teleop
