// robotlink/rapid/tcp_link.h — the byte-moving layer of the RAPID socket: TCP sockets
// with timeouts and '\n'-framed reads. No protocol knowledge; shared with the virtual controller.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "core/result.h"
#include "robotlink/rapid_message.h"
#include "robotlink/src/socket_address.h"

namespace periscope::robotlink::tcp {

// Owns one file descriptor; closes it on destruction.
class Socket {
 public:
  Socket() = default;
  explicit Socket(int fd) : fd_(fd) {}
  ~Socket() { close(); }
  Socket(Socket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  Socket& operator=(Socket&& o) noexcept;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  void close() noexcept;

 private:
  int fd_ = -1;
};

// Addresses are numeric IPv4 or IPv6 ("127.0.0.1", "::1").
// Connects with a timeout; TCP_NODELAY is set (one small message per round trip).
core::Result<Socket> connect(const std::string& address, int port, int timeout_ms);
constexpr int kListenBacklog = 64;  // bursts of connections wait here, never refused

// Listens on address:port (SO_REUSEADDR), backlog kListenBacklog. Port 0 picks a free port; see
// localPort().
core::Result<Socket> listen(const std::string& address, int port);
int localPort(const Socket& s);
// Waits up to timeout_ms for a connection; an invalid Socket on timeout. `peer` (nullable) gets
// the client's address.
core::Result<Socket> accept(const Socket& listener, int timeout_ms,
                            net::SocketAddress* peer = nullptr);

// Sends every byte (MSG_NOSIGNAL). An error if the peer has gone.
core::Status sendAll(const Socket& s, std::string_view bytes);
// Sends a small message without waiting at all: an error if it did not fit the socket's
// buffer at once (a peer that does not read its replies) or the peer has gone.
core::Status sendNow(const Socket& s, std::string_view bytes);

// Accumulates bytes into lines of at most kRapidMaxMessageChars. A line longer than that is
// handed out as it stands (the decoder rejects it as too long) and the rest up to the next
// '\n' is skipped, so one bad message never desynchronises the stream.
class LineReader {
 public:
  enum class Event { kLine, kTimeout, kClosed, kError };
  // Waits up to timeout_ms for one complete line (0: only what is already waiting, never
  // blocks). On kLine, line() holds it (with '\n', or 81
  // characters without one if it was too long). A readable `wake_fd` (an eventfd, -1: none)
  // ends the wait early as kTimeout, its count drained: another thread has news for the caller.
  Event next(const Socket& s, int timeout_ms, int wake_fd = -1);
  std::span<const char> line() const { return {line_.data(), line_len_}; }
  void reset() {
    len_ = 0;
    skipping_ = false;
  }

 private:
  bool extract();
  std::array<char, 512> buf_{};
  std::size_t len_ = 0;
  std::array<char, kRapidMaxMessageChars + 1> line_{};
  std::size_t line_len_ = 0;
  bool skipping_ = false;
};

}  // namespace periscope::robotlink::tcp
