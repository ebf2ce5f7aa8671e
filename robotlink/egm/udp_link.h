// robotlink/egm/udp_link.h — the byte-moving layer of EGM: one UDP socket, non-blocking.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <span>
#include <string>

#include "core/result.h"

namespace periscope::robotlink::udp {

class Socket {
 public:
  // Binds address:port (port 0: any free port).
  static core::Result<Socket> bind(const std::string& address, int port);
  Socket() = default;
  ~Socket();
  Socket(Socket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  Socket& operator=(Socket&& o) noexcept;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  int port() const;
  // Waits up to timeout_ms for a datagram to be readable; false on timeout.
  bool waitReadable(int timeout_ms) const;
  // Non-blocking read; -1 when nothing is waiting. A datagram larger than `buf` is truncated
  // and reported with its full size (> buf.size()), so the caller can reject it.
  long receive(std::span<std::uint8_t> buf, sockaddr_in& from) const;
  bool send(std::span<const std::uint8_t> bytes, const sockaddr_in& to) const;

 private:
  explicit Socket(int fd) : fd_(fd) {}
  int fd_ = -1;
};

core::Result<sockaddr_in> ipv4Address(const std::string& address, int port);

}  // namespace periscope::robotlink::udp
