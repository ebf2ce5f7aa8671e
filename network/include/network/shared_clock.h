// network/shared_clock.h — one time base across the robot node and the headset: the node
// serves its CLOCK_MONOTONIC (core::Clock) in GStreamer's network time protocol; the headset
// follows it with a GstNetClientClock (GStreamer's network clock protocol) and so knows node time
// minus headset time (the offset) and how far that could be off (half the round trip of the
// observation it rests on: the unknown asymmetry of the path).
//
// The node stamps each frame with its own core::Clock capture time; the headset subtracts the
// offset and gets the capture time in its own core::Clock (docs/network.md, "Shared time").
// Threads: both classes are safe from any thread; the server runs its socket on a thread of its
// own, the follower's socket is GStreamer's.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"

namespace periscope::network {

// Node side: answers time requests on address:port (0 = a free port) with core::Clock time,
// from `headset_address` only (any port of it); requests from any other host are dropped and
// counted, never answered. Its own thread serves GStreamer's net time protocol (the one a
// GstNetTimeProvider speaks, which answers anyone).
class NodeClockServer {
 public:
  static core::Result<std::unique_ptr<NodeClockServer>> start(const std::string& address, int port,
                                                              const std::string& headset_address);
  std::uint64_t answered() const;          // time requests answered (any thread)
  std::uint64_t strangersDropped() const;  // requests from other hosts, dropped
  ~NodeClockServer();
  NodeClockServer(const NodeClockServer&) = delete;
  NodeClockServer& operator=(const NodeClockServer&) = delete;
  int port() const { return port_; }

 private:
  NodeClockServer() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

struct ClockEstimate {
  bool synchronised = false;            // the follower has locked on (offset is meaningful)
  core::DurationNs offset_ns = 0;       // node core::Clock minus headset core::Clock
  core::DurationNs uncertainty_ns = 0;  // half the round trip of the observation used
  core::DurationNs rtt_ns = 0;          // mean round trip of the time requests
};

// Headset side: follows the node's clock at address:port.
class NodeClockFollower {
 public:
  static core::Result<std::unique_ptr<NodeClockFollower>> start(const std::string& address,
                                                                int port);
  ~NodeClockFollower();
  NodeClockFollower(const NodeClockFollower&) = delete;
  NodeClockFollower& operator=(const NodeClockFollower&) = delete;
  // The offset from the newest observations (cheap: a bus poll and a scan of 8 samples).
  ClockEstimate estimate();

 private:
  NodeClockFollower() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::network
