// robotlink/egm/udp_link.cpp — POSIX UDP socket for EGM.
#include "robotlink/egm/udp_link.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace periscope::robotlink::udp {

core::Result<Socket> Socket::bind(const std::string& address, int port) {
  auto sa = net::SocketAddress::numeric(address, port);
  if (!sa) return sa.error();
  Socket s(::socket(sa->family(), SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0), sa->family());
  if (s.fd_ < 0) return core::Error{std::string("UDP socket(): ") + std::strerror(errno)};
  if (::bind(s.fd_, sa->get(), sa->length()) != 0)
    return core::Error{"bind UDP " + net::hostPort(address, port) + ": " + std::strerror(errno)};
  return s;
}

Socket::~Socket() {
  if (fd_ >= 0) ::close(fd_);
}

Socket& Socket::operator=(Socket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    family_ = o.family_;
    o.fd_ = -1;
  }
  return *this;
}

int Socket::port() const {
  net::SocketAddress sa;
  socklen_t len = net::SocketAddress::capacity();
  if (::getsockname(fd_, sa.get_mut(), &len) != 0) return -1;
  sa.setLength(len);
  return sa.port();
}

bool Socket::waitReadable(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0;
}

long Socket::receive(std::span<std::uint8_t> buf, net::SocketAddress& from) const {
  socklen_t len = net::SocketAddress::capacity();
  const ssize_t n = ::recvfrom(fd_, buf.data(), buf.size(), MSG_TRUNC, from.get_mut(), &len);
  if (n < 0) return -1;
  from.setLength(len);
  return static_cast<long>(n);
}

bool Socket::send(std::span<const std::uint8_t> bytes, const net::SocketAddress& to) const {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0, to.get(), to.length());
  return n == static_cast<ssize_t>(bytes.size());
}

}  // namespace periscope::robotlink::udp
