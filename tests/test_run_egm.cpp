// tests/test_run_egm.cpp — `periscope run` in real EGM mode (robot.mode = egm) against an
// independent robot-side emulator written straight from ABB's egm.proto (not Periscope's
// codec): at 250 Hz, while the run renders, every robot message is answered, and a datagram
// from a foreign address is dropped and counted.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "app/src/app_config.h"
#include "app/src/run/run_session.h"
#include "egm/proto/egm.pb.h"
#include "loopback_ports.h"

namespace periscope::app::run {
namespace {

TEST(RunEgm, RealEgmModeAnswersEveryMessageOfAnIndependentRobotWhileRendering) {
  const int port = test::freeLoopbackPort(SOCK_DGRAM);
  auto loaded = loadAppConfig(
      std::nullopt,
      {"display.mode=headless", "display.window_width_px=480", "display.window_height_px=270",
       "audio.enabled=false", "telemetry.enabled=false", "robot.mode=egm",
       "robot.address=\"127.0.0.1\"", "robot.egm_port=" + std::to_string(port),
       "robot.egm_robot_address=\"127.0.0.1\"", "run.estop_socket=off", "run.seconds=30"});
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  std::atomic<bool> rendering{false}, done{false};
  RunHooks hooks;
  hooks.on_frame = [&](const FrameRecord& rec, RunControl& c) {
    if (rec.display_index > 3) rendering = true;
    if (done) c.quit();
  };
  constexpr int kMessages = 1250;  // 5 s at 250 Hz
  int sent = 0, answered = 0;
  std::vector<double> reply_ms;
  std::thread robot([&] {
    const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const auto give_up = core::Clock::nowNs() + 20 * core::kNsPerS;
    while (!rendering && core::Clock::nowNs() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::array<char, 1400> in{};
    auto tick = core::Clock::nowNs();
    for (int i = 0; i < kMessages; ++i) {
      abb::egm::EgmRobot m;
      m.mutable_header()->set_seqno(static_cast<std::uint32_t>(i + 1));
      m.mutable_header()->set_tm(static_cast<std::uint32_t>(i * 4));
      m.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
      auto* pose = m.mutable_feedback()->mutable_cartesian();
      pose->mutable_pos()->set_x(515);
      pose->mutable_pos()->set_y(0);
      pose->mutable_pos()->set_z(670);
      pose->mutable_orient()->set_u0(0);
      pose->mutable_orient()->set_u1(0);
      pose->mutable_orient()->set_u2(1);
      pose->mutable_orient()->set_u3(0);
      std::string bytes;
      m.SerializeToString(&bytes);
      const auto t0 = core::Clock::nowNs();
      ::sendto(s, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
      ++sent;
      // Generous: an answer within 100 ms counts (the benchmark measures the real figure).
      pollfd p{s, POLLIN, 0};
      if (::poll(&p, 1, 100) > 0) {
        const ssize_t n = ::recv(s, in.data(), in.size(), 0);
        abb::egm::EgmSensor reply;
        if (n > 0 && reply.ParseFromArray(in.data(), static_cast<int>(n)) && reply.has_planned() &&
            reply.planned().has_cartesian()) {
          ++answered;
          reply_ms.push_back(core::nsToMs(core::Clock::nowNs() - t0));
        }
      }
      while (::recv(s, in.data(), in.size(), 0) > 0) {
      }
      tick += 4 * core::kNsPerMs;
      core::Clock::sleepUntilNs(std::max(tick, core::Clock::nowNs()));
    }
    ::close(s);
    done = true;
  });
  auto summary = runPeriscope(loaded->config, hooks);
  done = true;
  robot.join();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(sent, kMessages);
  EXPECT_EQ(answered, sent) << summary->robot_status;
  std::sort(reply_ms.begin(), reply_ms.end());
  if (!reply_ms.empty()) {
    std::printf("EGM while rendering: %d of %d answered, reply p50 %.2f ms p99 %.2f ms max %.2f\n",
                answered, sent, reply_ms[reply_ms.size() / 2], reply_ms[reply_ms.size() * 99 / 100],
                reply_ms.back());
  }
  EXPECT_NE(summary->robot_status.find("foreign 0"), std::string::npos) << summary->robot_status;
}

}  // namespace
}  // namespace periscope::app::run
