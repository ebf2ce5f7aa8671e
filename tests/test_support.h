// tests/test_support.h — helpers the test programs share: running the `periscope` binary.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace periscope::test {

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
