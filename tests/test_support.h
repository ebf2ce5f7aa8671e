// tests/test_support.h — helpers the test programs share: scratch folders, waiting for a
// condition with a generous bound, running the `periscope` binary.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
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

#ifdef PERISCOPE_EXE
// `periscope <args>` (the binary this build made; PERISCOPE_EXE from tests/CMakeLists.txt).
inline CliRun runPeriscope(const std::string& args) {
  return runCommand(std::string(PERISCOPE_EXE) + " " + args);
}
#endif

}  // namespace periscope::test
