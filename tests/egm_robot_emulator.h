// tests/egm_robot_emulator.h — the robot side of EGM written straight from ABB's egm.proto
// (protobuf, not Periscope's codec), for the tests and benchmarks that play an IRC5 against
// `periscope run` in robot.mode = egm (test_run_egm.cpp, bench_safety.cpp).
#pragma once

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "core/clock.h"
#include "egm/proto/egm.pb.h"

namespace periscope::test {

// Robot message `i` (from 0) of a 250 Hz stream into `m`: sequence number i + 1, controller time
// 4·i ms, the arm at rest (joints 0, 0, 0, 0, -80, -180°; the tool at (515, 0, 670) mm, pointing
// down) and RAPID running, as an IRC5 sends it.
inline void buildEgmRobotMessage(int i, abb::egm::EgmRobot& m) {
  m.Clear();
  m.mutable_header()->set_seqno(static_cast<std::uint32_t>(i + 1));
  m.mutable_header()->set_tm(static_cast<std::uint32_t>(i * 4));
  m.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
  auto* fb = m.mutable_feedback();
  for (const double joint_deg : {0.0, 0.0, 0.0, 0.0, -80.0, -180.0})
    fb->mutable_joints()->add_joints(joint_deg);
  auto* pose = fb->mutable_cartesian();
  pose->mutable_pos()->set_x(515);
  pose->mutable_pos()->set_y(0);
  pose->mutable_pos()->set_z(670);
  pose->mutable_orient()->set_u0(0);
  pose->mutable_orient()->set_u1(0);
  pose->mutable_orient()->set_u2(1);
  pose->mutable_orient()->set_u3(0);
  fb->mutable_time()->set_sec(static_cast<std::uint64_t>(i / 250));
  fb->mutable_time()->set_usec(static_cast<std::uint64_t>((i % 250) * 4000));
  m.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
}

// One robot's UDP socket on loopback, sending to the sensor at 127.0.0.1:port and reading its
// replies. Owned by the thread that plays the robot; the buffers are reused, so sending and
// waiting allocate nothing once warm.
class EgmRobotEmulator {
 public:
  explicit EgmRobotEmulator(int sensor_port)
      : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(sensor_port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~EgmRobotEmulator() {
    if (fd_ >= 0) ::close(fd_);
  }
  EgmRobotEmulator(const EgmRobotEmulator&) = delete;
  EgmRobotEmulator& operator=(const EgmRobotEmulator&) = delete;

  bool ok() const { return fd_ >= 0; }

  // Sends robot message `i` (buildEgmRobotMessage); returns when it was sent.
  core::TimestampNs send(int i) {
    buildEgmRobotMessage(i, message_);
    message_.SerializeToString(&bytes_);
    const core::TimestampNs sent_ns = core::Clock::nowNs();
    ::sendto(fd_, bytes_.data(), bytes_.size(), 0, reinterpret_cast<const sockaddr*>(&to_),
             sizeof(to_));
    return sent_ns;
  }

  // Waits until `deadline_ns` for a sensor reply that parses and carries a header sequence
  // number and a planned pose (datagrams that do not are skipped); true if one came.
  bool awaitReply(core::TimestampNs deadline_ns) {
    for (;;) {
      const auto left_ms = (deadline_ns - core::Clock::nowNs()) / core::kNsPerMs;
      if (left_ms < 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(1, left_ms))) <= 0) continue;
      const ssize_t n = ::recv(fd_, in_.data(), in_.size(), 0);
      if (n > 0 && reply_.ParseFromArray(in_.data(), static_cast<int>(n)) && reply_.has_planned() &&
          reply_.planned().has_cartesian() && reply_.header().has_seqno())
        return true;
    }
  }

  // Drops the replies already queued (late answers to earlier messages).
  void drain() {
    while (::recv(fd_, in_.data(), in_.size(), 0) > 0) {
    }
  }

 private:
  int fd_;
  sockaddr_in to_{};
  abb::egm::EgmRobot message_;
  abb::egm::EgmSensor reply_;
  std::string bytes_;
  std::array<char, 1400> in_{};
};

}  // namespace periscope::test
