// network/shared_clock.cpp — GstNetTimeProvider on the node, GstNetClientClock on the headset.
#include "network/shared_clock.h"

#include <gst/net/net.h>

#include <mutex>

#include "network/src/clock_estimate.h"
#include "network/src/gst_support.h"

namespace periscope::network {

using detail::GstPtr;

struct NodeClockServer::Impl {
  GstPtr<GstClock> clock;
  GstPtr<GstNetTimeProvider> provider;
};

core::Result<std::unique_ptr<NodeClockServer>> NodeClockServer::start(const std::string& address,
                                                                      int port) {
  if (auto st = detail::ensureGstreamer({}); !st) return st.error();
  std::unique_ptr<NodeClockServer> s(new NodeClockServer());
  s->impl_ = std::make_unique<Impl>();
  // A monotonic system clock reads CLOCK_MONOTONIC: the same time as core::Clock.
  s->impl_->clock.reset(GST_CLOCK(
      g_object_new(GST_TYPE_SYSTEM_CLOCK, "clock-type", GST_CLOCK_TYPE_MONOTONIC, nullptr)));
  GstNetTimeProvider* p = gst_net_time_provider_new(s->impl_->clock.get(), address.c_str(), port);
  if (!p)
    return core::Error{"network clock: cannot serve on " + address + ":" + std::to_string(port) +
                       " (network.node_address / network.clock_port; port in use?)"};
  s->impl_->provider.reset(p);
  gint bound = 0;
  g_object_get(p, "port", &bound, nullptr);
  s->port_ = bound;
  return s;
}

NodeClockServer::~NodeClockServer() = default;

// The estimate uses GstNetClientClock's observations (posted on its bus) rather than the clock's
// own rate regression: a regression over the first few samples of a loaded machine can be off
// by a percent and drift tens of ms before it settles, while the best observation's offset is
// within half its round trip of the truth (network/src/clock_estimate.h says when it is used).
struct NodeClockFollower::Impl {
  GstPtr<GstClock> clock;
  GstPtr<GstBus> bus;
  std::mutex mutex;  // guards the observations (estimate() may be called from several threads)
  detail::ClockObservations observations;
  core::DurationNs rtt_average_ns = 0;
};

core::Result<std::unique_ptr<NodeClockFollower>> NodeClockFollower::start(
    const std::string& address, int port) {
  if (auto st = detail::ensureGstreamer({}); !st) return st.error();
  if (port <= 0)
    return core::Error{"network clock: network.clock_port must name the node's clock port"};
  std::unique_ptr<NodeClockFollower> f(new NodeClockFollower());
  f->impl_ = std::make_unique<Impl>();
  GstClock* c = gst_net_client_clock_new("periscope-node-clock", address.c_str(), port, 0);
  if (!c)
    return core::Error{"network clock: cannot follow " + address + ":" + std::to_string(port)};
  f->impl_->clock.reset(c);
  // Poll often: the clock's filter then converges within a second on a LAN.
  g_object_set(c, "minimum-update-interval", static_cast<guint64>(20 * GST_MSECOND), nullptr);
  f->impl_->bus.reset(gst_bus_new());
  g_object_set(c, "bus", f->impl_->bus.get(), nullptr);
  return f;
}

NodeClockFollower::~NodeClockFollower() = default;

ClockEstimate NodeClockFollower::estimate() {
  std::lock_guard lock(impl_->mutex);
  Impl& m = *impl_;
  while (GstMessage* msg = gst_bus_pop_filtered(m.bus.get(), GST_MESSAGE_ELEMENT)) {
    const GstStructure* s = gst_message_get_structure(msg);
    GstClockTime local = 0, remote = 0, rtt = 0, rtt_average = 0;
    if (s && gst_structure_has_name(s, "gst-netclock-statistics") &&
        gst_structure_get_clock_time(s, "local", &local) &&
        gst_structure_get_clock_time(s, "remote", &remote) &&
        gst_structure_get_clock_time(s, "rtt", &rtt)) {
      m.observations.add({static_cast<core::TimestampNs>(local),
                          static_cast<core::TimestampNs>(remote),
                          static_cast<core::DurationNs>(rtt)});
      if (gst_structure_get_clock_time(s, "rtt-average", &rtt_average))
        m.rtt_average_ns = static_cast<core::DurationNs>(rtt_average);
    }
    gst_message_unref(msg);
  }
  return detail::estimateFrom(m.observations, m.rtt_average_ns);
}

}  // namespace periscope::network
