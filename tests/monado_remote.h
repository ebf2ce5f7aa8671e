// tests/monado_remote.h — Monado's remote driver for tests and benchmarks: an HMD and two Valve
// Index controllers whose buttons this client sets over TCP, selected for the runtime of this
// process by a config file in a fresh XDG_CONFIG_HOME, on a free port (never the driver's
// default 4242: tests run side by side).
//
// The wire format is Monado's src/xrt/drivers/remote/r_interface.h (header "mndrmt2"): one whole
// r_remote_data per write. The layout below mirrors that header; connect() checks it against
// the reset state the driver sends first (then its latest), so a Monado with another layout
// fails there, not silently. The driver zeroes a controller's inputs and marks them
// inactive while its `active` is false (r_device.c).
// Threads: one user at a time (the test's script thread).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include "core/clock.h"
#include "loopback_ports.h"

namespace periscope::test {

struct RemotePose {
  float qx = 0, qy = 0, qz = 0, qw = 1, x = 0, y = 0, z = 0;  // xrt_pose: quaternion, metres
};
struct RemoteController {
  RemotePose pose;
  float linear_velocity[3] = {}, angular_velocity[3] = {}, hand_curl[5] = {};
  float trigger_value = 0, squeeze_value = 0, squeeze_force = 0, thumbstick[2] = {};
  float trackpad_force = 0, trackpad[2] = {};
  bool hand_tracking_active = false, active = false, system_click = false, system_touch = false,
       a_click = false, a_touch = false, b_click = false, b_touch = false, trigger_click = false,
       trigger_touch = false, thumbstick_click = false, thumbstick_touch = false,
       trackpad_touch = false, pad[3] = {};
};
struct RemoteData {
  std::uint64_t header = 0;
  RemotePose hmd;
  RemoteController left, right;
};
static_assert(sizeof(RemoteController) == 120 && sizeof(RemoteData) == 280,
              "r_remote_data's layout (Monado's r_interface.h)");

class MonadoRemote {
 public:
  // Writes <config_home>/monado/config_v0.json and points XDG_CONFIG_HOME at it until the
  // destructor (Monado reads it when the process makes its OpenXR instance).
  explicit MonadoRemote(const std::filesystem::path& config_home)
      : port_(freeLoopbackPort(SOCK_STREAM)) {
    std::filesystem::create_directories(config_home / "monado");
    std::ofstream(config_home / "monado" / "config_v0.json")
        << R"({"active": "remote", "remote": {"version": 0, "port": )" << port_ << "}}\n";
    if (const char* old = std::getenv("XDG_CONFIG_HOME")) old_config_home_ = old;
    ::setenv("XDG_CONFIG_HOME", config_home.c_str(), 1);
  }
  ~MonadoRemote() {
    if (fd_ >= 0) ::close(fd_);
    if (old_config_home_) {
      ::setenv("XDG_CONFIG_HOME", old_config_home_->c_str(), 1);
    } else {
      ::unsetenv("XDG_CONFIG_HOME");
    }
  }
  MonadoRemote(const MonadoRemote&) = delete;
  MonadoRemote& operator=(const MonadoRemote&) = delete;

  // Connects once the runtime listens (it starts with the run's OpenXR instance) and reads the
  // driver's two greeting states. Empty on success, else why not.
  std::string connect(core::TimestampNs give_up_ns) {
    while (fd_ < 0 && core::Clock::nowNs() < give_up_ns) {
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(static_cast<std::uint16_t>(port_));
      inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
      if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0) {
        fd_ = fd;
      } else {
        ::close(fd);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    if (fd_ < 0) return "the remote driver never listened on port " + std::to_string(port_);
    std::array<RemoteData, 2> greeting{};
    if (!readAll(greeting.data(), sizeof(greeting))) return "no greeting from the remote driver";
    // The reset state of r_hub.c (its header field left 0): HMD at 1.6 m, both controllers
    // active, 0.2 m either side, 1.3 m up, 0.5 m ahead.
    const RemoteData& reset = greeting[0];
    if (reset.hmd.y != 1.6f || reset.hmd.qw != 1.0f || !reset.left.active || !reset.right.active ||
        reset.left.pose.x != -0.2f || reset.right.pose.x != 0.2f || reset.right.pose.z != -0.5f)
      return "the remote driver's reset state does not read as r_remote_data: another layout";
    data_ = greeting[1];
    std::memcpy(&data_.header, "mndrmt2", 8);  // R_HEADER_VALUE
    return {};
  }
  // Changes the state (both controllers, the HMD) and sends it whole; false if the socket closed.
  // `sent_ns`: when the write returned (core::Clock), for latency figures.
  bool set(const std::function<void(RemoteData&)>& change, core::TimestampNs* sent_ns = nullptr) {
    change(data_);
    const auto* p = reinterpret_cast<const char*>(&data_);
    for (std::size_t sent = 0; sent < sizeof(data_);) {
      // MSG_NOSIGNAL: a runtime that went away is an error here, not a SIGPIPE.
      const ssize_t n = ::send(fd_, p + sent, sizeof(data_) - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    if (sent_ns) *sent_ns = core::Clock::nowNs();
    return true;
  }
  int port() const { return port_; }

 private:
  bool readAll(void* out, std::size_t size) {
    auto* p = static_cast<char*>(out);
    for (std::size_t got = 0; got < size;) {
      const ssize_t n = ::read(fd_, p + got, size - got);
      if (n <= 0) return false;
      got += static_cast<std::size_t>(n);
    }
    return true;
  }
  int port_;
  std::optional<std::string> old_config_home_;
  int fd_ = -1;
  RemoteData data_;
};

}  // namespace periscope::test
