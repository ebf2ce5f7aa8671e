// teleop/src/owned_fd.h — what the stop and enable inputs share for their file descriptors (the
// joystick device, the e-stop socket, the wake pipes): one owner that closes it, and the OS's
// reason as an error.
#pragma once

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "core/result.h"

namespace periscope::teleop {

// `what: <strerror(errno)>`, read at the call, so call it right after the failing call.
inline core::Error osError(const std::string& what) {
  return core::Error{what + ": " + std::strerror(errno)};
}

// One owned file descriptor (-1: none); closed with its owner.
class OwnedFd {
 public:
  OwnedFd() = default;
  explicit OwnedFd(int fd) : fd_(fd) {}
  ~OwnedFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  OwnedFd(OwnedFd&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  OwnedFd& operator=(OwnedFd&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }
  int get() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace periscope::teleop
