// teleop/src/estop_socket.cpp — the e-stop control socket: private path checks, the answering
// thread, and the sender `periscope estop` uses.
#include "teleop/estop_socket.h"

#include <poll.h>
#include <pthread.h>
#include <pwd.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <thread>

#include "core/realtime_thread.h"
#include "teleop/src/owned_fd.h"

namespace periscope::teleop {
namespace {

core::Result<sockaddr_un> unixAddress(const std::string& path) {
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(sa.sun_path))
    return core::Error{"e-stop socket path '" + path + "' is empty or longer than " +
                       std::to_string(sizeof(sa.sun_path) - 1) + " characters"};
  std::memcpy(sa.sun_path, path.c_str(), path.size() + 1);
  return sa;
}

// "uid 65534 (nobody)"
std::string ownerText(uid_t uid) {
  std::string out = "uid " + std::to_string(uid);
  std::array<char, 1024> buf{};
  passwd pw{};
  passwd* found = nullptr;
  if (::getpwuid_r(uid, &pw, buf.data(), buf.size(), &found) == 0 && found)
    out += std::string(" (") + found->pw_name + ")";
  return out;
}

std::string modeText(mode_t mode) {
  std::array<char, 8> buf{};
  std::snprintf(buf.data(), buf.size(), "%04o", static_cast<unsigned>(mode & 07777));
  return buf.data();
}

// A stranger's file here could take the stop away: refuse it, naming it and its owner.
core::Status requireOwnedByMe(const std::string& what, const std::string& path,
                              const struct stat& st) {
  if (st.st_uid == ::getuid()) return {};
  return core::Error{what + " " + path + " is owned by " + ownerText(st.st_uid) +
                     ", not by this user (" + ownerText(::getuid()) +
                     "): another user may be squatting it, so `periscope estop` would not reach "
                     "this run. Remove it, set run.estop_socket to a path in a directory of your "
                     "own, or start with --no-estop-socket"};
}

// The socket's directory: nobody else may replace the socket file in it after it is bound.
core::Status checkParentDirectory(const std::string& path) {
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) return osError("e-stop socket directory " + dir);
  if (st.st_uid != ::getuid() && st.st_uid != 0)
    return requireOwnedByMe("e-stop socket directory", dir, st);
  const bool others_write = (st.st_mode & (S_IWGRP | S_IWOTH)) != 0;
  if (others_write && (st.st_mode & S_ISVTX) == 0)
    return core::Error{"e-stop socket directory " + dir + " (mode " + modeText(st.st_mode) +
                       ") is writable by other users without the sticky bit: they could replace "
                       "the socket. Use a private directory (run.estop_socket)"};
  return {};
}

// An existing file at the path: ours and dead (left by a killed run) is removed; anything
// else is refused.
core::Status clearStalePath(const std::string& path, const sockaddr_un& sa) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return {};
    return osError("e-stop socket " + path);
  }
  if (auto ok = requireOwnedByMe("e-stop socket", path, st); !ok) return ok;
  if (!S_ISSOCK(st.st_mode))
    return core::Error{"e-stop socket path " + path + " exists and is not a socket"};
  OwnedFd probe(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&sa), sizeof(sa)) == 0)
    return core::Error{"e-stop socket " + path +
                       " is in use by another periscope run (give this run its own "
                       "run.estop_socket)"};
  if (::unlink(path.c_str()) != 0) return osError("e-stop socket: remove stale " + path);
  return {};
}

core::Result<OwnedFd> bindSocket(const std::string& path) {
  auto sa = unixAddress(path);
  if (!sa) return sa.error();
  if (auto st = checkParentDirectory(path); !st) return st.error();
  if (auto st = clearStalePath(path, *sa); !st) return st.error();
  OwnedFd s(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (s.get() < 0) return osError("e-stop socket");
  // bind() fails (EADDRINUSE) if someone created the path since the check: never shared.
  if (::bind(s.get(), reinterpret_cast<const sockaddr*>(&*sa), sizeof(*sa)) != 0)
    return osError("e-stop socket: bind " + path);
  // Sending to a Unix socket needs write permission on it: only this user.
  if (::chmod(path.c_str(), 0600) != 0) {
    ::unlink(path.c_str());
    return osError("e-stop socket: chmod 0600 " + path);
  }
  return s;
}

std::int64_t realtimeNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::string defaultEstopSocketPath() {
  if (const char* dir = std::getenv("XDG_RUNTIME_DIR"); dir && *dir)
    return std::string(dir) + "/periscope-estop.sock";
  const char* tmp = std::getenv("TMPDIR");
  const std::string base = tmp && *tmp ? tmp : "/tmp";
  return base + "/periscope-estop-" + std::to_string(::getuid()) + "/estop.sock";
}

core::Status preparePrivateDirectory(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    return osError("e-stop socket directory " + dir);
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) return osError("e-stop socket directory " + dir);
  if (!S_ISDIR(st.st_mode))
    return core::Error{"e-stop socket directory " + dir + " is not a directory (a symlink?)"};
  if (auto ok = requireOwnedByMe("e-stop socket directory", dir, st); !ok) return ok;
  if ((st.st_mode & 077) != 0)
    return core::Error{"e-stop socket directory " + dir + " has mode " + modeText(st.st_mode) +
                       ": other users may use it; it must be 0700 (chmod 700 it)"};
  return {};
}

struct EstopSocket::Impl {
  std::string path;
  int realtime_priority = 0;
  StopFn on_stop;
  OwnedFd sock;
  OwnedFd wake;  // eventfd: the destructor wakes the thread
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> acknowledged{0};
  std::thread thread;

  ~Impl() { ::unlink(path.c_str()); }
  void run();
  void serveOne();
};

EstopSocket::EstopSocket(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

core::Result<std::unique_ptr<EstopSocket>> EstopSocket::start(const std::string& path,
                                                              bool prepare_directory,
                                                              int realtime_priority,
                                                              StopFn on_stop) {
  if (prepare_directory) {
    if (auto st = preparePrivateDirectory(std::filesystem::path(path).parent_path().string()); !st)
      return st.error();
  }
  auto bound = bindSocket(path);
  if (!bound) return bound.error();
  auto impl = std::make_unique<Impl>();
  impl->path = path;  // from here on the destructor removes the file
  impl->sock = std::move(*bound);
  impl->realtime_priority = realtime_priority;
  impl->on_stop = std::move(on_stop);
  impl->wake = OwnedFd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (impl->wake.get() < 0) return osError("e-stop socket: eventfd");
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<EstopSocket>(new EstopSocket(std::move(impl)));
}

EstopSocket::~EstopSocket() {
  impl_->stop.store(true);
  const std::uint64_t one = 1;
  (void)!::write(impl_->wake.get(), &one, sizeof(one));
  if (impl_->thread.joinable()) impl_->thread.join();
}

const std::string& EstopSocket::path() const {
  return impl_->path;
}

std::uint64_t EstopSocket::acknowledged() const {
  return impl_->acknowledged.load();
}

void EstopSocket::Impl::run() {
  pthread_setname_np(pthread_self(), "estop-socket");
  // A stop on a busy machine must not wait behind whole scheduler slices.
  if (const auto why = core::requestRealtimePriority(realtime_priority); !why.empty())
    spdlog::warn(
        "e-stop: no real-time priority for the control socket's thread ({}); running at normal "
        "priority (give the process CAP_SYS_NICE or an rtprio limit, or set "
        "run.estop_realtime_priority = 0)",
        why);
  std::array<pollfd, 2> fds{};
  while (!stop.load()) {
    fds[0] = {wake.get(), POLLIN, 0};
    fds[1] = {sock.get(), POLLIN, 0};
    if (::poll(fds.data(), fds.size(), -1) < 0 && errno != EINTR) {
      spdlog::error("e-stop socket: poll: {}", std::strerror(errno));
      return;
    }
    if (fds[1].revents & POLLIN) serveOne();
  }
}

// Every queued datagram: stop first, then answer its sender (when it has an address).
void EstopSocket::Impl::serveOne() {
  std::array<char, 64> buf{};
  sockaddr_un from{};
  socklen_t from_len = sizeof(from);
  while (::recvfrom(sock.get(), buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from),
                    &from_len) >= 0) {
    on_stop(core::Clock::nowNs());
    if (from_len > sizeof(sa_family_t)) {
      const std::string ack =
          "held " + std::to_string(realtimeNs()) + " " + std::to_string(::getpid()) + "\n";
      if (::sendto(sock.get(), ack.data(), ack.size(), MSG_DONTWAIT,
                   reinterpret_cast<const sockaddr*>(&from), from_len) >= 0)
        acknowledged.fetch_add(1);
    }
    from_len = sizeof(from);
  }
}

namespace {

std::string noAnswer(const std::string& path, int timeout_ms, const std::string& why) {
  return "no run answered within " + std::to_string(timeout_ms) + " ms on " + path + " (" + why +
         ")";
}

// "held <realtime_ns> <pid>\n"
bool parseAck(const char* text, EstopAck& out) {
  long long ns = 0;
  long pid = 0;
  if (std::sscanf(text, "held %lld %ld", &ns, &pid) != 2 || pid <= 0) return false;
  out.held_realtime_ns = ns;
  out.pid = pid;
  return true;
}

}  // namespace

core::Result<EstopAck> sendEstop(const std::string& path, int timeout_ms) {
  auto sa = unixAddress(path);
  if (!sa) return sa.error();
  OwnedFd s(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (s.get() < 0) return osError("e-stop socket");
  // An autobound (abstract) address of our own, so the run can answer; connect() then admits
  // answers from the run's socket only.
  sockaddr_un self{};
  self.sun_family = AF_UNIX;
  if (::bind(s.get(), reinterpret_cast<const sockaddr*>(&self), sizeof(sa_family_t)) != 0)
    return osError("e-stop: bind an answer address");
  if (::connect(s.get(), reinterpret_cast<const sockaddr*>(&*sa), sizeof(*sa)) != 0)
    return core::Error{noAnswer(path, timeout_ms, std::strerror(errno))};
  static constexpr char kMessage[] = "estop\n";
  if (::send(s.get(), kMessage, sizeof(kMessage) - 1, 0) != sizeof(kMessage) - 1)
    return core::Error{noAnswer(path, timeout_ms, std::strerror(errno))};
  pollfd p{s.get(), POLLIN, 0};
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        give_up - std::chrono::steady_clock::now());
    if (left.count() <= 0) return core::Error{noAnswer(path, timeout_ms, "no acknowledgement")};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) return core::Error{noAnswer(path, timeout_ms, "no acknowledgement")};
    std::array<char, 128> buf{};
    const ssize_t got = ::recv(s.get(), buf.data(), buf.size() - 1, 0);
    if (got < 0) return core::Error{noAnswer(path, timeout_ms, std::strerror(errno))};
    EstopAck ack;
    if (!parseAck(buf.data(), ack))
      return core::Error{noAnswer(path, timeout_ms, "a malformed answer")};
    return ack;
  }
}

std::string formatRealtimeNs(std::int64_t realtime_ns) {
  const std::time_t s = static_cast<std::time_t>(realtime_ns / 1'000'000'000);
  const int ms = static_cast<int>((realtime_ns % 1'000'000'000) / 1'000'000);
  std::tm local{};
  ::localtime_r(&s, &local);
  std::array<char, 64> date{}, zone{};
  std::strftime(date.data(), date.size(), "%Y-%m-%d %H:%M:%S", &local);
  std::strftime(zone.data(), zone.size(), "%Z", &local);
  std::array<char, 8> millis{};
  std::snprintf(millis.data(), millis.size(), ".%03d ", ms);
  return std::string(date.data()) + millis.data() + zone.data();
}

}  // namespace periscope::teleop
