// robotlink/egm/udp_link.cpp — POSIX UDP socket for EGM.
#include "egm/udp_link.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace periscope::robotlink::udp {

core::Result<sockaddr_in> ipv4Address(const std::string& address, int port) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &sa.sin_addr) != 1)
    return core::Error{"'" + address + "' is not an IPv4 address"};
  return sa;
}

core::Result<Socket> Socket::bind(const std::string& address, int port) {
  auto sa = ipv4Address(address, port);
  if (!sa) return sa.error();
  Socket s(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (s.fd_ < 0) return core::Error{std::string("UDP socket(): ") + std::strerror(errno)};
  if (::bind(s.fd_, reinterpret_cast<const sockaddr*>(&*sa), sizeof(sockaddr_in)) != 0)
    return core::Error{"bind UDP " + address + ":" + std::to_string(port) + ": " +
                       std::strerror(errno)};
  return s;
}

Socket::~Socket() {
  if (fd_ >= 0) ::close(fd_);
}

Socket& Socket::operator=(Socket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

int Socket::port() const {
  sockaddr_in sa{};
  socklen_t len = sizeof(sa);
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len) != 0) return -1;
  return ntohs(sa.sin_port);
}

bool Socket::waitReadable(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0;
}

long Socket::receive(std::span<std::uint8_t> buf, sockaddr_in& from) const {
  socklen_t len = sizeof(from);
  const ssize_t n =
      ::recvfrom(fd_, buf.data(), buf.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &len);
  return n < 0 ? -1 : static_cast<long>(n);
}

bool Socket::send(std::span<const std::uint8_t> bytes, const sockaddr_in& to) const {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to), sizeof(to));
  return n == static_cast<ssize_t>(bytes.size());
}

}  // namespace periscope::robotlink::udp
