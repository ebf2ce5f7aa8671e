// robotlink/rapid/tcp_link.cpp — POSIX TCP sockets with poll() timeouts.
#include "robotlink/rapid/tcp_link.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "core/clock.h"
#include "robotlink/src/socket_address.h"

namespace periscope::robotlink::tcp {
namespace {

core::Error osError(const std::string& what) {
  return core::Error{what + ": " + std::strerror(errno)};
}

}  // namespace

Socket& Socket::operator=(Socket&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void Socket::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

core::Result<Socket> connect(const std::string& address, int port, int timeout_ms) {
  auto sa = net::SocketAddress::numeric(address, port);
  if (!sa) return sa.error();
  Socket s(::socket(sa->family(), SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!s.valid()) return osError("socket()");
  const std::string where = net::hostPort(address, port);
  if (::connect(s.fd(), sa->get(), sa->length()) != 0) {
    if (errno != EINPROGRESS) return osError("connect to " + where);
    pollfd p{s.fd(), POLLOUT, 0};
    const int n = ::poll(&p, 1, timeout_ms);
    if (n == 0) return core::Error{"connect to " + where + ": timed out"};
    if (n < 0) return osError("connect to " + where);
    int err = 0;
    socklen_t len = sizeof(err);
    ::getsockopt(s.fd(), SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) {
      errno = err;
      return osError("connect to " + where);
    }
  }
  const int one = 1;
  ::setsockopt(s.fd(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return s;
}

core::Result<Socket> listen(const std::string& address, int port) {
  auto sa = net::SocketAddress::numeric(address, port);
  if (!sa) return sa.error();
  Socket s(::socket(sa->family(), SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!s.valid()) return osError("socket()");
  const int one = 1;
  ::setsockopt(s.fd(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  const std::string where = net::hostPort(address, port);
  if (::bind(s.fd(), sa->get(), sa->length()) != 0) return osError("bind " + where);
  if (::listen(s.fd(), kListenBacklog) != 0) return osError("listen on " + where);
  return s;
}

int localPort(const Socket& s) {
  net::SocketAddress sa;
  socklen_t len = net::SocketAddress::capacity();
  if (::getsockname(s.fd(), sa.get_mut(), &len) != 0) return -1;
  sa.setLength(len);
  return sa.port();
}

core::Result<Socket> accept(const Socket& listener, int timeout_ms, net::SocketAddress* peer) {
  pollfd p{listener.fd(), POLLIN, 0};
  const int n = ::poll(&p, 1, timeout_ms);
  if (n < 0 && errno != EINTR) return osError("poll on listening socket");
  if (n <= 0) return Socket();
  net::SocketAddress from;
  socklen_t from_len = net::SocketAddress::capacity();
  Socket c(::accept4(listener.fd(), from.get_mut(), &from_len, SOCK_NONBLOCK | SOCK_CLOEXEC));
  if (!c.valid()) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ECONNABORTED) return Socket();
    return osError("accept");
  }
  const int one = 1;
  ::setsockopt(c.fd(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  from.setLength(from_len);
  if (peer) *peer = from;
  return c;
}

core::Status sendAll(const Socket& s, std::string_view bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(s.fd(), bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
      pollfd p{s.fd(), POLLOUT, 0};
      if (::poll(&p, 1, 100) <= 0) return core::Error{"send: peer not reading"};
      continue;
    }
    return osError("send");
  }
  return {};
}

bool LineReader::extract() {
  while (len_ > 0) {
    const char* begin = buf_.data();
    const void* nl = std::memchr(begin, '\n', len_);
    const std::size_t upto =
        nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) + 1 : len_;
    if (skipping_) {
      std::memmove(buf_.data(), begin + upto, len_ - upto);
      len_ -= upto;
      if (nl) skipping_ = false;
      continue;
    }
    if (nl && upto <= kRapidMaxMessageChars) {
      std::memcpy(line_.data(), begin, upto);
      line_len_ = upto;
      std::memmove(buf_.data(), begin + upto, len_ - upto);
      len_ -= upto;
      return true;
    }
    if (upto > kRapidMaxMessageChars) {
      // Too long: hand out 81 characters so the decoder says why, skip to the next '\n'.
      std::memcpy(line_.data(), begin, kRapidMaxMessageChars + 1);
      line_len_ = kRapidMaxMessageChars + 1;
      const std::size_t used = nl ? upto : len_;
      std::memmove(buf_.data(), begin + used, len_ - used);
      len_ -= used;
      skipping_ = !nl;
      return true;
    }
    return false;  // a partial line, wait for more
  }
  return false;
}

core::Status sendNow(const Socket& s, std::string_view bytes) {
  const ssize_t n = ::send(s.fd(), bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(bytes.size())) return {};
  if (n >= 0 || errno == EAGAIN || errno == EWOULDBLOCK)
    return core::Error{"send: peer not reading its replies"};
  return osError("send");
}

LineReader::Event LineReader::next(const Socket& s, int timeout_ms, int wake_fd) {
  if (extract()) return Event::kLine;
  if (timeout_ms <= 0) {
    // Non-blocking: read whatever is waiting now.
    for (;;) {
      const ssize_t got = ::recv(s.fd(), buf_.data() + len_, buf_.size() - len_, MSG_DONTWAIT);
      if (got == 0) return Event::kClosed;
      if (got < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return Event::kTimeout;
        return Event::kError;
      }
      len_ += static_cast<std::size_t>(got);
      if (extract()) return Event::kLine;
    }
  }
  const core::TimestampNs deadline = core::Clock::nowNs() + timeout_ms * core::kNsPerMs;
  for (;;) {
    const auto left_ms =
        static_cast<int>((deadline - core::Clock::nowNs() + core::kNsPerMs - 1) / core::kNsPerMs);
    if (left_ms <= 0) return Event::kTimeout;
    std::array<pollfd, 2> p{{{s.fd(), POLLIN, 0}, {wake_fd, POLLIN, 0}}};
    const int n = ::poll(p.data(), wake_fd >= 0 ? 2 : 1, left_ms);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Event::kError;
    }
    if (n == 0) return Event::kTimeout;
    if (wake_fd >= 0 && (p[1].revents & POLLIN) && !(p[0].revents & (POLLIN | POLLHUP | POLLERR))) {
      std::uint64_t count = 0;
      while (::read(wake_fd, &count, sizeof(count)) < 0 && errno == EINTR) {
      }
      return Event::kTimeout;
    }
    const ssize_t got = ::recv(s.fd(), buf_.data() + len_, buf_.size() - len_, 0);
    if (got == 0) return Event::kClosed;
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
      return Event::kError;
    }
    len_ += static_cast<std::size_t>(got);
    if (extract()) return Event::kLine;
  }
}

}  // namespace periscope::robotlink::tcp
