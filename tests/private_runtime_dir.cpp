// tests/private_runtime_dir.cpp — linked into every test program: before main(), points
// XDG_RUNTIME_DIR at a fresh private directory of this process's own, so runs in tests that
// run side by side (ctest -j) each get their own default e-stop socket (teleop/estop_socket.h)
// instead of refusing to start because another test's run answers on the shared one.
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace {

std::string& runtimeDir() {
  static std::string dir;
  return dir;
}

const bool kPrepared = [] {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / "periscope-test-runtime-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) return false;  // mode 0700 by definition
  runtimeDir() = tmpl;
  ::setenv("XDG_RUNTIME_DIR", tmpl.c_str(), 1);
  std::atexit([] {
    std::error_code ec;
    std::filesystem::remove_all(runtimeDir(), ec);
  });
  return true;
}();

}  // namespace
