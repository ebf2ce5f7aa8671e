// tests/test_support.h — helpers the test programs share: scratch folders, waiting for a
// condition with a generous bound, running the `periscope` binary (to its end, or in the
// background while waiting for it to say it is ready).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>

namespace periscope::test {

// This test process's scratch root, <tmp>/periscope_test_<pid>: unique per process, so test
// programs run in parallel never share files. Removed when the program exits, unless
// PERISCOPE_KEEP_TEST_FILES is set (to look at what a test wrote).
inline const std::filesystem::path& tempRoot() {
  struct Root {
    pid_t owner = ::getpid();
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("periscope_test_" + std::to_string(::getpid()));
    Root() { std::filesystem::create_directories(path); }
    ~Root() {
      // A forked child that exits normally must not delete its parent's files.
      if (::getpid() != owner || std::getenv("PERISCOPE_KEEP_TEST_FILES")) return;
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Root root;
  return root.path;
}

// An empty folder <tempRoot()>/<name>, emptied first if a previous case left it.
inline std::filesystem::path freshTempDir(const std::string& name) {
  const auto dir = tempRoot() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A path for one file in this process's scratch root (the file is not created).
inline std::filesystem::path tempFile(const std::string& name) {
  return tempRoot() / name;
}

// Polls `pred` every 2 ms until it holds or `timeout` passes; the last answer of `pred`. The
// bound is generous on purpose: tests run on a loaded 2-core machine, and a correct program
// only ever waits for the first poll that holds.
template <class Pred>
bool waitUntil(Pred pred, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

struct CliRun {
  int exit_code = -1;  // -1: could not start, or did not exit normally
  std::string out;     // stdout and stderr together
};

// Runs `command_line` through the shell with stderr folded into stdout; waits for it to end.
inline CliRun runCommand(const std::string& command_line) {
  CliRun r;
  FILE* p = popen((command_line + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;)
    r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Runs `command_line` through the shell (stderr folded into stdout) on a thread of its own,
// keeping its output as it comes: a test waits for the line that says the program is ready
// rather than sleeping for a guess, and may ask it to stop (SIGINT) once it has what it needs.
// The destructor stops it and waits for it to end.
class BackgroundCommand {
 public:
  explicit BackgroundCommand(const std::string& command_line) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      ended_ = true;
      return;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    // "exec": the shell becomes the program, so pid_ is the program's own (stop() reaches it).
    const std::string script = "exec " + command_line;
    const char* argv[] = {"/bin/sh", "-c", script.c_str(), nullptr};
    const int err =
        posix_spawn(&pid_, "/bin/sh", &actions, nullptr, const_cast<char**>(argv), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    if (err != 0) {
      ::close(fds[0]);
      pid_ = -1;
      ended_ = true;
      return;
    }
    thread_ = std::thread([this, fd = fds[0]] { collect(fd); });
  }
  ~BackgroundCommand() {
    stop();
    if (thread_.joinable()) thread_.join();
  }
  BackgroundCommand(const BackgroundCommand&) = delete;
  BackgroundCommand& operator=(const BackgroundCommand&) = delete;

  // True once the output holds `text`; false if the program ended first or `timeout` passed.
  bool waitForOutput(std::string_view text,
                     std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    waitUntil(
        [&] {
          std::lock_guard lock(mutex_);
          return ended_ || out_.find(text) != std::string::npos;
        },
        timeout);
    return output().find(text) != std::string::npos;
  }
  std::string output() const {
    std::lock_guard lock(mutex_);
    return out_;
  }
  // Asks the program to stop, as Ctrl-C would; nothing if it already ended.
  void stop() {
    std::lock_guard lock(mutex_);
    if (!ended_ && pid_ > 0) ::kill(pid_, SIGINT);
  }
  // Sends `sig` (SIGKILL: the program dies at once, as a crash or a pulled cable would).
  void signal(int sig) {
    std::lock_guard lock(mutex_);
    if (!ended_ && pid_ > 0) ::kill(pid_, sig);
  }
  // Waits for the program to end: its exit code and all its output.
  CliRun wait() {
    if (thread_.joinable()) thread_.join();
    std::lock_guard lock(mutex_);
    return CliRun{exit_code_, out_};
  }

 private:
  void collect(int fd) {
    std::array<char, 4096> buf;
    for (;;) {
      const ssize_t n = ::read(fd, buf.data(), buf.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      std::lock_guard lock(mutex_);
      out_.append(buf.data(), static_cast<std::size_t>(n));
    }
    ::close(fd);
    // Waited for without reaping, then reaped under the lock: stop() never signals a pid that
    // was reaped and may have been reused.
    siginfo_t info{};
    while (::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOWAIT) != 0 &&
           errno == EINTR) {
    }
    std::lock_guard lock(mutex_);
    int status = 0;
    if (::waitpid(pid_, &status, 0) == pid_)
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    ended_ = true;
  }

  mutable std::mutex mutex_;
  pid_t pid_ = -1;
  std::string out_;
  int exit_code_ = -1;
  bool ended_ = false;
  std::thread thread_;
};

#ifdef PERISCOPE_EXE
// `periscope <args>` (the binary this build made; PERISCOPE_EXE from tests/CMakeLists.txt).
inline CliRun runPeriscope(const std::string& args) {
  return runCommand(std::string(PERISCOPE_EXE) + " " + args);
}
// The same, in the background.
inline std::string periscopeCommand(const std::string& args) {
  return std::string(PERISCOPE_EXE) + " " + args;
}
#endif

}  // namespace periscope::test
