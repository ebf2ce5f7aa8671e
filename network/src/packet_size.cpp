// network/src/packet_size.cpp — the node's RTP packet size from the path MTU (IP_MTU, IPV6_MTU).
#include "network/src/packet_size.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace periscope::network::detail {
namespace {

// The discard port: connect() needs one, and nothing is ever sent to it.
constexpr std::uint16_t kQueryPort = 9;

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

core::Result<int> pathUdpPayloadBytes(const std::string& address) {
  sockaddr_storage to{};
  socklen_t to_len = 0;
  int level = 0, option = 0, headers = 0;
  auto* v4 = reinterpret_cast<sockaddr_in*>(&to);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&to);
  if (::inet_pton(AF_INET, address.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(kQueryPort);
    to_len = sizeof(sockaddr_in);
    level = IPPROTO_IP;
    option = IP_MTU;
    headers = kIpv4UdpHeaderBytes;
  } else if (::inet_pton(AF_INET6, address.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(kQueryPort);
    to_len = sizeof(sockaddr_in6);
    level = IPPROTO_IPV6;
    option = IPV6_MTU;
    headers = kIpv6UdpHeaderBytes;
  } else {
    return core::Error{"'" + address + "' is not a numeric IPv4 or IPv6 address"};
  }
  Fd s{::socket(to.ss_family, SOCK_DGRAM | SOCK_CLOEXEC, 0)};
  if (s.fd < 0) return core::Error{std::string("no UDP socket: ") + std::strerror(errno)};
  // A UDP connect() only picks the route (and its MTU); no packet leaves.
  if (::connect(s.fd, reinterpret_cast<const sockaddr*>(&to), to_len) != 0)
    return core::Error{"no usable route to " + address + " (connect: " + std::strerror(errno) +
                       ")"};
  int mtu = 0;
  socklen_t len = sizeof(mtu);
  if (::getsockopt(s.fd, level, option, &mtu, &len) != 0)
    return core::Error{"the kernel has no path MTU towards " + address + ": " +
                       std::strerror(errno)};
  if (mtu <= headers)
    return core::Error{fmt::format("path MTU {} towards {} is too small", mtu, address)};
  return std::min(mtu - headers, kMaxUdpPayloadBytes);
}

PacketSize choosePacketSize(const NetworkConfig& c) {
  PacketSize out;
  if (c.mtu_bytes != 0) {
    out.mtu_bytes = c.mtu_bytes;
    out.source = "network.mtu_bytes";
    return out;
  }
  auto path = pathUdpPayloadBytes(c.headset_address);
  if (!path) {
    out.fell_back = true;
    out.source = "network.mtu_bytes = 0 (auto), but " + path.error().message +
                 "; falling back to " + std::to_string(kFallbackMtuBytes);
    return out;
  }
  out.mtu_bytes = *path;
  out.source = "the path MTU towards " + c.headset_address;
  return out;
}

int resolveMtuBytes(const NetworkConfig& c, const char* who) {
  const PacketSize size = choosePacketSize(c);
  if (size.fell_back)
    spdlog::warn("robot-node: {} RTP packets of {} bytes: {}", who, size.mtu_bytes, size.source);
  else
    spdlog::info("robot-node: {} RTP packets of up to {} bytes ({})", who, size.mtu_bytes,
                 size.source);
  return size.mtu_bytes;
}

}  // namespace periscope::network::detail
