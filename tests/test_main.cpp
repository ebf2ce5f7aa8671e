// tests/test_main.cpp — every test program's main (in place of gtest_main): before any
// test runs, the process gets a runtime directory of its own, so what a run creates there by
// default (the e-stop control socket, $XDG_RUNTIME_DIR/periscope-estop.sock) is private to the
// program and its children. Test programs run in parallel (`ctest -j2`) then never meet at a
// per-user path, and a test never reaches the socket of a run the developer has open.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "test_support.h"

int main(int argc, char** argv) {
  const auto runtime_dir = periscope::test::tempRoot() / "xdg-runtime";
  std::filesystem::create_directories(runtime_dir);
  // As the XDG Base Directory spec requires of XDG_RUNTIME_DIR: owned by the user, mode 0700.
  if (::chmod(runtime_dir.c_str(), 0700) != 0 ||
      ::setenv("XDG_RUNTIME_DIR", runtime_dir.c_str(), 1) != 0) {
    std::perror(("test main: private XDG_RUNTIME_DIR " + runtime_dir.string()).c_str());
    return 1;
  }
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
