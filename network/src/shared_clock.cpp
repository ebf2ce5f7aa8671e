// network/shared_clock.cpp — the node's clock server (GStreamer's net time protocol, answering
// only the headset), GstNetClientClock on the headset.
#include "network/shared_clock.h"

#include <gst/net/net.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <thread>

#include "network/src/clock_estimate.h"
#include "network/src/gst_support.h"

namespace periscope::network {

using detail::GstPtr;

namespace {

// GStreamer's network clock packet (gstnettimepacket.h): the client's local time and the
// server's time, big-endian nanoseconds; the server fills in the second and sends it back.
constexpr std::size_t kTimePacketBytes = 16;

core::Result<sockaddr_storage> numericAddress(const std::string& address, int port,
                                              socklen_t& length) {
  addrinfo hints{};
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(address.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || !found)
    return core::Error{"network clock: '" + address + "' is not a numeric IPv4 or IPv6 address"};
  sockaddr_storage out{};
  std::memcpy(&out, found->ai_addr, found->ai_addrlen);
  length = found->ai_addrlen;
  ::freeaddrinfo(found);
  return out;
}

// The host part only: the headset's clock client sends from a port of its own choosing.
bool sameHost(const sockaddr_storage& a, const sockaddr_storage& b) {
  if (a.ss_family != b.ss_family) return false;
  if (a.ss_family == AF_INET)
    return reinterpret_cast<const sockaddr_in&>(a).sin_addr.s_addr ==
           reinterpret_cast<const sockaddr_in&>(b).sin_addr.s_addr;
  return std::memcmp(&reinterpret_cast<const sockaddr_in6&>(a).sin6_addr,
                     &reinterpret_cast<const sockaddr_in6&>(b).sin6_addr, sizeof(in6_addr)) == 0;
}

void putBigEndian64(std::uint8_t* out, std::uint64_t v) {
  for (int i = 7; i >= 0; --i, v >>= 8) out[i] = static_cast<std::uint8_t>(v & 0xff);
}

}  // namespace

struct NodeClockServer::Impl {
  int sock = -1;
  int wake = -1;  // eventfd: the destructor wakes the thread
  sockaddr_storage headset{};
  std::atomic<std::uint64_t> answered{0}, strangers{0};
  std::thread thread;

  ~Impl() {
    if (thread.joinable()) {
      const std::uint64_t one = 1;
      (void)!::write(wake, &one, sizeof(one));
      thread.join();
    }
    if (sock >= 0) ::close(sock);
    if (wake >= 0) ::close(wake);
  }
  void run();
  void answerOne();
};

void NodeClockServer::Impl::run() {
  pthread_setname_np(pthread_self(), "node-clock");
  std::array<pollfd, 2> fds{};
  for (;;) {
    fds[0] = {wake, POLLIN, 0};
    fds[1] = {sock, POLLIN, 0};
    if (::poll(fds.data(), fds.size(), -1) < 0 && errno != EINTR) return;
    if (fds[0].revents & POLLIN) return;
    if (fds[1].revents & POLLIN) answerOne();
  }
}

void NodeClockServer::Impl::answerOne() {
  std::array<std::uint8_t, 64> buf{};
  sockaddr_storage from{};
  socklen_t from_len = sizeof(from);
  const ssize_t got = ::recvfrom(sock, buf.data(), buf.size(), MSG_DONTWAIT,
                                 reinterpret_cast<sockaddr*>(&from), &from_len);
  if (got < 0) return;
  // A stranger learns nothing (not even that a clock is here) and cannot use the node to
  // reflect datagrams at a third party.
  if (!sameHost(from, headset)) {
    if (strangers.fetch_add(1) == 0)
      spdlog::warn(
          "network clock: dropping time requests from an address other than "
          "network.headset_address (counted; this is said once)");
    return;
  }
  if (got != static_cast<ssize_t>(kTimePacketBytes)) return;
  putBigEndian64(buf.data() + 8, static_cast<std::uint64_t>(core::Clock::nowNs()));
  // Counted before it is sent: whoever reads the answer also sees it counted.
  answered.fetch_add(1);
  (void)::sendto(sock, buf.data(), kTimePacketBytes, MSG_DONTWAIT,
                 reinterpret_cast<const sockaddr*>(&from), from_len);
}

core::Result<std::unique_ptr<NodeClockServer>> NodeClockServer::start(
    const std::string& address, int port, const std::string& headset_address) {
  socklen_t len = 0, headset_len = 0;
  auto bind_to = numericAddress(address, port, len);
  if (!bind_to) return bind_to.error();
  auto headset = numericAddress(headset_address, 0, headset_len);
  if (!headset) return headset.error();
  std::unique_ptr<NodeClockServer> s(new NodeClockServer());
  s->impl_ = std::make_unique<Impl>();
  Impl& m = *s->impl_;
  m.headset = *headset;
  m.sock = ::socket(bind_to->ss_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  m.wake = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (m.sock < 0 || m.wake < 0 ||
      ::bind(m.sock, reinterpret_cast<const sockaddr*>(&*bind_to), len) != 0)
    return core::Error{"network clock: cannot serve on " + address + ":" + std::to_string(port) +
                       " (network.node_address / network.clock_port): " + std::strerror(errno)};
  sockaddr_storage bound{};
  socklen_t bound_len = sizeof(bound);
  ::getsockname(m.sock, reinterpret_cast<sockaddr*>(&bound), &bound_len);
  s->port_ =
      ntohs(bound.ss_family == AF_INET ? reinterpret_cast<const sockaddr_in&>(bound).sin_port
                                       : reinterpret_cast<const sockaddr_in6&>(bound).sin6_port);
  m.thread = std::thread([&m] { m.run(); });
  return s;
}

NodeClockServer::~NodeClockServer() = default;

std::uint64_t NodeClockServer::answered() const {
  return impl_->answered.load();
}

std::uint64_t NodeClockServer::strangersDropped() const {
  return impl_->strangers.load();
}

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
