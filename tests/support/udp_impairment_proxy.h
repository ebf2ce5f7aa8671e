// tests/support/udp_impairment_proxy.h — a UDP relay on loopback that impairs what it forwards:
// loss, delay, jitter, reordering, duplication and outages (the kernel's netem is not available
// on the test machines). Tests and benchmarks put it between the robot node and the headset; it
// lives in the test support library, never in the product's periscope::network.
//
// Datagrams arriving on the listening port are forwarded, from one socket of the proxy's own,
// to `forward_port` on `forward_address`. Each datagram: dropped with loss_percent; otherwise
// sent after delay_ms plus a uniform jitter in [-jitter_ms, +jitter_ms] (never before 0, and
// never before the datagram ahead of it: jitter alone keeps the order, as a queue does), with
// reorder_percent of them held an extra reorder_ms past later ones, and duplicate_percent sent
// twice. Replies the target sends back to the proxy's socket are relayed, impaired the same
// way, to the latest sender (a two-way protocol such as SRT works through it).
// During an outage everything is dropped. Deterministic for a given seed.
//
// Threads: one relay thread; setImpairment(), setOutage() and counters from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/result.h"

namespace periscope::network {

struct Impairment {
  double loss_percent = 0;
  double delay_ms = 0;
  double jitter_ms = 0;
  double reorder_percent = 0;
  double reorder_ms = 5;  // extra hold of a reordered datagram
  double duplicate_percent = 0;
};

struct ProxyCounters {
  std::uint64_t received = 0;
  std::uint64_t forwarded = 0;     // datagrams sent (duplicates included)
  std::uint64_t lost = 0;          // dropped by loss_percent, both ways
  std::uint64_t replies_lost = 0;  // of those, replies (target back to sender)
  std::uint64_t outage_dropped = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;
};

class UdpImpairmentProxy {
 public:
  // Listens on listen_address:listen_port (0: a free port; see listenPort()).
  static core::Result<std::unique_ptr<UdpImpairmentProxy>> start(
      const std::string& listen_address, int listen_port, const std::string& forward_address,
      int forward_port, Impairment impairment = {}, std::uint64_t seed = 1);
  ~UdpImpairmentProxy();
  UdpImpairmentProxy(const UdpImpairmentProxy&) = delete;
  UdpImpairmentProxy& operator=(const UdpImpairmentProxy&) = delete;

  int listenPort() const { return listen_port_; }
  void setImpairment(const Impairment& impairment);
  void setOutage(bool dead);  // true: the link is dead until set false
  ProxyCounters counters() const;

 private:
  UdpImpairmentProxy() = default;
  void run();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int listen_port_ = 0;
};

}  // namespace periscope::network
