// tests/support/udp_impairment_proxy.cpp — poll() on the listening socket, a time-ordered queue
// of datagrams due, a seeded generator deciding each one's fate.
#include "support/udp_impairment_proxy.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <queue>
#include <random>
#include <utility>
#include <vector>

#include "core/clock.h"

namespace periscope::network {
namespace {

struct Due {
  core::TimestampNs send_ns = 0;
  std::uint64_t order = 0;  // ties keep arrival order
  bool reply = false;       // from the target back to the sender
  std::vector<std::uint8_t> bytes;
  bool operator>(const Due& o) const {
    return send_ns != o.send_ns ? send_ns > o.send_ns : order > o.order;
  }
};

core::Result<sockaddr_in> parseAddress(const std::string& address, int port, const char* what) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &sa.sin_addr) != 1)
    return core::Error{std::string(what) + " '" + address + "' is not an IPv4 address"};
  return sa;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

struct UdpImpairmentProxy::Impl {
  Fd in, out;
  sockaddr_in target{};
  sockaddr_in client{};  // the latest sender on the listening port: where replies go
  bool have_client = false;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> outage{false};
  mutable std::mutex mutex;  // guards impairment and counters
  Impairment impairment;
  ProxyCounters counters;
  std::mt19937_64 rng;
};

core::Result<std::unique_ptr<UdpImpairmentProxy>> UdpImpairmentProxy::start(
    const std::string& listen_address, int listen_port, const std::string& forward_address,
    int forward_port, Impairment impairment, std::uint64_t seed) {
  auto listen = parseAddress(listen_address, listen_port, "proxy listen address");
  if (!listen) return listen.error();
  auto target = parseAddress(forward_address, forward_port, "proxy forward address");
  if (!target) return target.error();
  std::unique_ptr<UdpImpairmentProxy> p(new UdpImpairmentProxy());
  p->impl_ = std::make_unique<Impl>();
  Impl& m = *p->impl_;
  m.target = *target;
  m.impairment = impairment;
  m.rng.seed(seed);
  m.in.fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  m.out.fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (m.in.fd < 0 || m.out.fd < 0)
    return core::Error{std::string("proxy: socket: ") + std::strerror(errno)};
  // A raw frame is a burst of up to 64 kB datagrams: the default buffers hold three of them, and
  // the proxy must lose only what it is told to.
  for (const int fd : {m.in.fd, m.out.fd}) {
    constexpr int kBufferBytes = 8 * 1024 * 1024;
    for (const auto& [force, plain] :
         {std::pair{SO_RCVBUFFORCE, SO_RCVBUF}, std::pair{SO_SNDBUFFORCE, SO_SNDBUF}})
      if (::setsockopt(fd, SOL_SOCKET, force, &kBufferBytes, sizeof(kBufferBytes)) != 0)
        ::setsockopt(fd, SOL_SOCKET, plain, &kBufferBytes, sizeof(kBufferBytes));
  }
  if (::bind(m.in.fd, reinterpret_cast<const sockaddr*>(&*listen), sizeof(*listen)) != 0)
    return core::Error{"proxy: cannot bind " + listen_address + ":" + std::to_string(listen_port) +
                       ": " + std::strerror(errno)};
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  ::getsockname(m.in.fd, reinterpret_cast<sockaddr*>(&bound), &len);
  p->listen_port_ = ntohs(bound.sin_port);
  sockaddr_in out_bind = *listen;
  out_bind.sin_port = 0;
  if (::bind(m.out.fd, reinterpret_cast<const sockaddr*>(&out_bind), sizeof(out_bind)) != 0)
    return core::Error{std::string("proxy: cannot bind its sending socket: ") +
                       std::strerror(errno)};
  m.thread = std::thread([raw = p.get()] { raw->run(); });
  return p;
}

UdpImpairmentProxy::~UdpImpairmentProxy() {
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
}

void UdpImpairmentProxy::setImpairment(const Impairment& impairment) {
  std::lock_guard lock(impl_->mutex);
  impl_->impairment = impairment;
}

void UdpImpairmentProxy::setOutage(bool dead) {
  impl_->outage.store(dead);
}

ProxyCounters UdpImpairmentProxy::counters() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

void UdpImpairmentProxy::run() {
  Impl& m = *impl_;
  std::priority_queue<Due, std::vector<Due>, std::greater<>> queue;
  std::uint64_t order = 0;
  std::vector<std::uint8_t> buffer(65536);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  core::TimestampNs last_in_order_ns[2] = {0, 0};  // per direction
  // Decides one datagram's fate (under m.mutex) and queues its copies.
  auto admit = [&](std::size_t n, bool reply, core::TimestampNs now) {
    ++m.counters.received;
    if (m.outage.load()) {
      ++m.counters.outage_dropped;
      return;
    }
    const Impairment& imp = m.impairment;
    if (uniform(m.rng) * 100.0 < imp.loss_percent) {
      ++m.counters.lost;
      if (reply) ++m.counters.replies_lost;
      return;
    }
    const double delay_ms = imp.delay_ms + (2.0 * uniform(m.rng) - 1.0) * imp.jitter_ms;
    // Jitter alone keeps the order (a queue on the path varies, it does not overtake);
    // reordering is its own knob: a reordered datagram is held back past later ones.
    core::TimestampNs send_ns = now + core::msToNs(std::max(0.0, delay_ms));
    if (uniform(m.rng) * 100.0 < imp.reorder_percent) {
      send_ns += core::msToNs(imp.reorder_ms);
      ++m.counters.reordered;
    } else {
      send_ns = std::max(send_ns, last_in_order_ns[reply]);
      last_in_order_ns[reply] = send_ns;
    }
    const int copies = uniform(m.rng) * 100.0 < imp.duplicate_percent ? 2 : 1;
    if (copies == 2) ++m.counters.duplicated;
    for (int i = 0; i < copies; ++i) {
      Due d;
      d.send_ns = send_ns;
      d.order = order++;
      d.reply = reply;
      d.bytes.assign(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
      queue.push(std::move(d));
    }
  };
  while (!m.stop.load()) {
    core::TimestampNs now = core::Clock::nowNs();
    int timeout_ms = 20;
    if (!queue.empty())
      timeout_ms = static_cast<int>(
          std::clamp<core::DurationNs>((queue.top().send_ns - now) / core::kNsPerMs, 0, 20));
    pollfd pfd[2] = {{m.in.fd, POLLIN, 0}, {m.out.fd, POLLIN, 0}};
    if (::poll(pfd, 2, timeout_ms) > 0) {
      // Drain everything waiting, so a burst (one raw video frame) is not paced by poll().
      if (pfd[0].revents & POLLIN) {
        for (;;) {
          sockaddr_in from{};
          socklen_t from_len = sizeof(from);
          const ssize_t n = ::recvfrom(m.in.fd, buffer.data(), buffer.size(), MSG_DONTWAIT,
                                       reinterpret_cast<sockaddr*>(&from), &from_len);
          if (n < 0) break;
          now = core::Clock::nowNs();
          std::lock_guard lock(m.mutex);
          m.client = from;
          m.have_client = true;
          admit(static_cast<std::size_t>(n), false, now);
        }
      }
      // Replies from the target (SRT's acknowledgements and retransmission requests, a
      // handshake) go back to the sender through the same impairment.
      if (pfd[1].revents & POLLIN) {
        for (;;) {
          const ssize_t n = ::recv(m.out.fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
          if (n < 0) break;
          now = core::Clock::nowNs();
          std::lock_guard lock(m.mutex);
          if (m.have_client) admit(static_cast<std::size_t>(n), true, now);
        }
      }
    }
    now = core::Clock::nowNs();
    while (!queue.empty() && queue.top().send_ns <= now) {
      const Due& d = queue.top();
      {
        // Counted before the send: a receiver woken by the datagram may read the counters before
        // this thread runs again, and must find it counted.
        std::lock_guard lock(m.mutex);
        ++m.counters.forwarded;
      }
      if (d.reply)
        ::sendto(m.in.fd, d.bytes.data(), d.bytes.size(), 0,
                 reinterpret_cast<const sockaddr*>(&m.client), sizeof(m.client));
      else
        ::sendto(m.out.fd, d.bytes.data(), d.bytes.size(), 0,
                 reinterpret_cast<const sockaddr*>(&m.target), sizeof(m.target));
      queue.pop();
    }
  }
}

}  // namespace periscope::network
