// robotlink/src/socket_address.cpp — numeric IPv4/IPv6 socket addresses through getaddrinfo.
#include "robotlink/src/socket_address.h"

#include <arpa/inet.h>
#include <netdb.h>

#include <cstring>

namespace periscope::robotlink::net {
namespace {

// The 4 IPv4 bytes of an AF_INET address or of an IPv4-mapped AF_INET6 one; nullptr otherwise.
const std::uint8_t* ipv4Bytes(const sockaddr_storage& s) {
  if (s.ss_family == AF_INET)
    return reinterpret_cast<const std::uint8_t*>(
        &reinterpret_cast<const sockaddr_in*>(&s)->sin_addr);
  if (s.ss_family == AF_INET6) {
    const auto& a = reinterpret_cast<const sockaddr_in6*>(&s)->sin6_addr;
    if (IN6_IS_ADDR_V4MAPPED(&a)) return reinterpret_cast<const std::uint8_t*>(&a) + 12;
  }
  return nullptr;
}

}  // namespace

core::Result<SocketAddress> SocketAddress::numeric(const std::string& address, int port) {
  if (port < 0 || port > 65535)
    return core::Error{"port " + std::to_string(port) + " is not 0..65535"};
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  const int rc = ::getaddrinfo(address.c_str(), service.c_str(), &hints, &found);
  if (rc != 0 || !found) return core::Error{"'" + address + "' is not an IPv4 or IPv6 address"};
  SocketAddress sa;
  std::memcpy(&sa.storage_, found->ai_addr, found->ai_addrlen);
  sa.length_ = static_cast<socklen_t>(found->ai_addrlen);
  ::freeaddrinfo(found);
  return sa;
}

int SocketAddress::port() const {
  if (family() == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(&storage_)->sin_port);
  if (family() == AF_INET6)
    return ntohs(reinterpret_cast<const sockaddr_in6*>(&storage_)->sin6_port);
  return -1;
}

std::string SocketAddress::host() const {
  if (family() != AF_INET && family() != AF_INET6) return "";
  char text[NI_MAXHOST] = "";
  if (::getnameinfo(get(), length_, text, sizeof(text), nullptr, 0, NI_NUMERICHOST) != 0)
    return "?";
  return text;
}

std::string SocketAddress::text() const {
  return hostPort(host(), port());
}

bool SocketAddress::sameHost(const SocketAddress& other) const {
  const std::uint8_t* a4 = ipv4Bytes(storage_);
  const std::uint8_t* b4 = ipv4Bytes(other.storage_);
  if (a4 || b4) return a4 && b4 && std::memcmp(a4, b4, 4) == 0;
  if (family() != AF_INET6 || other.family() != AF_INET6) return false;
  const auto& a = *reinterpret_cast<const sockaddr_in6*>(&storage_);
  const auto& b = *reinterpret_cast<const sockaddr_in6*>(&other.storage_);
  if (std::memcmp(&a.sin6_addr, &b.sin6_addr, sizeof(in6_addr)) != 0) return false;
  // A link-local address names a host only together with its interface.
  return a.sin6_scope_id == 0 || b.sin6_scope_id == 0 || a.sin6_scope_id == b.sin6_scope_id;
}

std::string hostPort(const std::string& host, int port) {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

}  // namespace periscope::robotlink::net
