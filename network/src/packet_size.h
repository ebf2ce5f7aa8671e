// network/src/packet_size.h — how large the node's RTP packets are: network.mtu_bytes when it is
// set, else the path MTU the kernel knows towards network.headset_address (internal header).
//
// On loopback the path carries 64 kB datagrams, on an Ethernet LAN 1500-byte packets (9000 with
// jumbo frames); raw video's datagram count per frame, not its bytes, is what a small packet
// costs. The query sends nothing: a UDP socket connected to the headset only looks the route up.
#pragma once

#include <string>

#include "core/result.h"
#include "network/network_config.h"

namespace periscope::network::detail {

inline constexpr int kIpv4UdpHeaderBytes = 20 + 8;
inline constexpr int kIpv6UdpHeaderBytes = 40 + 8;
inline constexpr int kMaxUdpPayloadBytes = 65535 - kIpv4UdpHeaderBytes;  // 65507
// The packet size when the path cannot be asked (a WAN-safe size below every common MTU).
inline constexpr int kFallbackMtuBytes = 1400;
// What a packet grows by after the payloader cut it to its MTU: the NTP-64 header extension
// (16 bytes with its header and padding), a ULPFEC parity packet's headers over the largest
// packet it protects (FEC header 10 + long-mask level header 8), and a resend's original
// sequence number in front of its payload (RTX, 2: a full-size parity packet resent would
// otherwise be 2 bytes over, fragmented on a LAN and unsendable at 65507 on loopback).
// mtu_bytes bounds what goes on the wire, so the payloaders get this much less, whether or
// not parity or resends are on (one size for every configuration).
inline constexpr int kNtp64ExtensionBytes = 16;
inline constexpr int kFecHeaderBytes = 18;
inline constexpr int kRtxOriginalSeqBytes = 2;
inline constexpr int kRtpGrowthBytes =
    kNtp64ExtensionBytes + kFecHeaderBytes + kRtxOriginalSeqBytes;

// The largest UDP payload the kernel's route towards `address` (a numeric IPv4 or IPv6 literal)
// carries unfragmented: its path MTU less the IP and UDP headers, capped at kMaxUdpPayloadBytes.
// An error names the address and the kernel's reason (no route, broadcast, not an address).
core::Result<int> pathUdpPayloadBytes(const std::string& address);

struct PacketSize {
  int mtu_bytes = kFallbackMtuBytes;  // the largest RTP packet (UDP payload) in force
  std::string source;                 // how it was chosen, for the log: "path MTU towards ..."
  bool fell_back = false;             // auto, but the path could not be asked
};

// mtu_bytes when it is not 0; with 0 (auto) the path's size towards headset_address, or
// kFallbackMtuBytes when the query fails (source then says why).
PacketSize choosePacketSize(const NetworkConfig& c);

// choosePacketSize, logged: info with the size chosen and why, a warning on the fallback. `who`
// names the stream ("video", "audio").
int resolveMtuBytes(const NetworkConfig& c, const char* who);

}  // namespace periscope::network::detail
