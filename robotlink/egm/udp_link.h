// robotlink/egm/udp_link.h — the byte-moving layer of EGM: one UDP socket, non-blocking.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "core/result.h"
#include "robotlink/src/socket_address.h"

namespace periscope::robotlink::udp {

class Socket {
 public:
  // Binds address:port, a numeric IPv4 or IPv6 address (port 0: any free port).
  static core::Result<Socket> bind(const std::string& address, int port);
  Socket() = default;
  ~Socket();
  Socket(Socket&& o) noexcept : fd_(o.fd_), family_(o.family_) { o.fd_ = -1; }
  Socket& operator=(Socket&& o) noexcept;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  int port() const;
  int family() const { return family_; }  // AF_INET or AF_INET6
  // Waits up to timeout_ms for a datagram to be readable; false on timeout.
  bool waitReadable(int timeout_ms) const;
  // Non-blocking read; -1 when nothing is waiting. A datagram larger than `buf` is truncated
  // and reported with its full size (> buf.size()), so the caller can reject it.
  long receive(std::span<std::uint8_t> buf, net::SocketAddress& from) const;
  bool send(std::span<const std::uint8_t> bytes, const net::SocketAddress& to) const;

 private:
  Socket(int fd, int family) : fd_(fd), family_(family) {}
  int fd_ = -1;
  int family_ = AF_UNSPEC;
};

}  // namespace periscope::robotlink::udp
