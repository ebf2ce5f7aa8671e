// robotlink/src/socket_address.h — one IPv4 or IPv6 socket address, the value both controller
// links (RAPID over TCP, EGM over UDP) and the virtual controller bind, connect and answer with.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <string>

#include "core/result.h"

namespace periscope::robotlink::net {

// A sockaddr_storage and its length: copyable bytewise, owns nothing, so the EGM reply thread
// can receive into one and answer it without allocating.
class SocketAddress {
 public:
  SocketAddress() = default;
  // A numeric IPv4 ("127.0.0.1") or IPv6 ("::1", "fe80::1%eth0") address and a port 0..65535.
  // Host names are resolved earlier, once, by resolveRobotAddress (robot_link.h).
  static core::Result<SocketAddress> numeric(const std::string& address, int port);

  int family() const { return storage_.ss_family; }  // AF_INET, AF_INET6; AF_UNSPEC if empty
  const sockaddr* get() const { return reinterpret_cast<const sockaddr*>(&storage_); }
  socklen_t length() const { return length_; }
  // For recvfrom()/accept()/getsockname(): fill get_mut() up to capacity(), then setLength().
  sockaddr* get_mut() { return reinterpret_cast<sockaddr*>(&storage_); }
  static constexpr socklen_t capacity() { return sizeof(sockaddr_storage); }
  void setLength(socklen_t length) { length_ = length; }

  int port() const;          // -1 if empty
  std::string host() const;  // numeric: "127.0.0.1", "::1"; "" if empty
  std::string text() const;  // "127.0.0.1:6511", "[::1]:6511"
  // The same host, port ignored; an IPv4-mapped IPv6 address (::ffff:a.b.c.d, what a dual-stack
  // socket reports for an IPv4 peer) is the same host as a.b.c.d.
  bool sameHost(const SocketAddress& other) const;

 private:
  sockaddr_storage storage_{};
  socklen_t length_ = 0;
};

// Formats host and port for messages: "127.0.0.1:1025", "[::1]:1025".
std::string hostPort(const std::string& host, int port);

}  // namespace periscope::robotlink::net
