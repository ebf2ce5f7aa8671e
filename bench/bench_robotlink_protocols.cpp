// bench/bench_robotlink_protocols.cpp — RAPID/EGM codec cost, pose -> bytes on the wire, and the
// EGM reply time per robot message at 250 Hz (goal: p99 <= 1 ms on loopback, no missed cycle).
//
// BM_FifoWakeLateness250Hz is the machine's own floor: a SCHED_FIFO thread's wake lateness at
// 250 Hz with no EGM at all. The 250 Hz runs last PERISCOPE_EGM_BENCH_S seconds (default 10):
//   PERISCOPE_EGM_BENCH_S=60 ./build/bench/bench_robotlink_protocols --benchmark_filter=Egm250Hz
// with the robot stand-in at normal priority (stand_in_fifo:0) and at SCHED_FIFO 30 (:1).
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/clock.h"
#include "robotlink/egm/udp_link.h"
#include "robotlink/egm_codec.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/rapid_message.h"
#include "robotlink/src/socket_address.h"

namespace periscope::robotlink {
namespace {

using core::Clock;

core::Pose homePose() {
  JointsRad q{0, 0, 0, 0, core::degToRad(-80), core::degToRad(-180)};
  return core::Pose::fromTransform(irb140Forward(q), Clock::nowNs());
}

void BM_RapidEncodeCommand(benchmark::State& state) {
  RapidCommand c;
  c.position_mm = homePose().position_mm;
  c.orientation = homePose().orientation;
  RapidBuffer buf;
  for (auto _ : state) {
    ++c.seq;
    benchmark::DoNotOptimize(encodeCommand(c, buf));
  }
}
BENCHMARK(BM_RapidEncodeCommand);

void BM_RapidDecodeCommand(benchmark::State& state) {
  const std::string line = "P,1,460.3,0.0,768.5,0.70711,0.00000,0.70711,0.00000,246\n";
  for (auto _ : state) benchmark::DoNotOptimize(decodeCommand({line.data(), line.size()}));
}
BENCHMARK(BM_RapidDecodeCommand);

// A pose -> encoded line -> sent -> read by the controller's socket on loopback (the link and
// codec layers; the session adds up to 1 ms of idle polling before it sends).
void BM_RapidPoseToWire(benchmark::State& state) {
  auto listener = tcp::listen("127.0.0.1", 0);
  auto client = tcp::connect("127.0.0.1", tcp::localPort(*listener), 1000);
  auto server = tcp::accept(*listener, 5000);
  if (!client || !server || !server->valid()) {
    state.SkipWithError("no connection");
    return;
  }
  tcp::LineReader reader;
  RapidCommand c;
  c.position_mm = homePose().position_mm;
  c.orientation = homePose().orientation;
  RapidBuffer buf;
  for (auto _ : state) {
    const auto t0 = Clock::nowNs();
    ++c.seq;
    (void)tcp::sendAll(*client, std::string_view(buf.data(), encodeCommand(c, buf)));
    if (reader.next(*server, 1000) != tcp::LineReader::Event::kLine) {
      state.SkipWithError("no line");
      return;
    }
    state.SetIterationTime(core::nsToS(Clock::nowNs() - t0));
  }
}
BENCHMARK(BM_RapidPoseToWire)->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_EgmDecodeRobot(benchmark::State& state) {
  EgmCodec codec;
  EgmRobotMessage m;
  m.has_joints = m.has_pose = true;
  m.feedback_position_mm = homePose().position_mm;
  m.feedback_orientation = homePose().orientation;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  const std::size_t n = codec.encodeRobot(m, buf);
  for (auto _ : state) benchmark::DoNotOptimize(codec.decodeRobot({buf.data(), n}));
}
BENCHMARK(BM_EgmDecodeRobot);

void BM_EgmEncodeSensor(benchmark::State& state) {
  EgmCodec codec;
  EgmSensorMessage s;
  s.position_mm = homePose().position_mm;
  s.orientation = homePose().orientation;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  for (auto _ : state) {
    ++s.seqno;
    benchmark::DoNotOptimize(codec.encodeSensor(s, buf));
  }
}
BENCHMARK(BM_EgmEncodeSensor);

// The calling thread at SCHED_FIFO `priority` (0: normal scheduling); false, with a note on
// stderr, where the process may not.
bool scheduleThisThread(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  const int err =
      pthread_setschedparam(pthread_self(), priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp);
  if (err != 0)
    std::fprintf(stderr,
                 "note: the robot stand-in may not run SCHED_FIFO %d (%s); it runs at normal "
                 "priority, and its own waits for a CPU count in its figures\n",
                 priority, std::strerror(err));
  return err == 0;
}

// A robot stand-in sends EgmRobot every 4 ms; each reply's time from send to receipt is one
// sample (it bounds the server's reply time from above). A reply that takes longer than 100 ms
// is unanswered; one that comes after the next 4 ms tick is late. A stand-in that fell a whole
// cycle behind (starved of CPU itself) starts its schedule afresh instead of sending a burst.
// range(0) = 1 runs the stand-in at SCHED_FIFO 30, above the reply thread's 20, as a real
// IRC5 is a real-time machine of its own; 0 at normal priority. stand_in_wake_max_us is how
// late the stand-in itself woke for its tick at worst: a late reply with a small reply time was
// the stand-in's lateness, not the server's.
void BM_Egm250HzReplyTime(benchmark::State& state) {
  const bool stand_in_fifo = state.range(0) != 0;
  const bool fifo_granted = stand_in_fifo && scheduleThisThread(30);
  const char* env = std::getenv("PERISCOPE_EGM_BENCH_S");
  const double seconds = env ? std::max(1.0, std::atof(env)) : 10.0;
  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  so.realtime_priority = 20;  // as robot.egm_realtime_priority's default; falls back if refused
  auto server = EgmSensorServer::start(so, nullptr);
  auto robot = udp::Socket::bind("127.0.0.1", 0);
  if (!server || !robot) {
    state.SkipWithError("sockets");
    return;
  }
  auto to = net::SocketAddress::numeric("127.0.0.1", (*server)->port());
  EgmCodec codec;
  std::array<std::uint8_t, kEgmMaxMessageBytes> out{}, in{};
  std::vector<double> reply_us;
  std::uint64_t unanswered = 0, late = 0, behind = 0;
  double wake_max_us = 0, late_reply_max_us = 0;
  for (auto _ : state) {
    const auto period = 4 * core::kNsPerMs;
    const auto cycles = static_cast<int>(seconds * 250.0);
    reply_us.reserve(static_cast<std::size_t>(cycles));
    auto tick = Clock::nowNs();
    core::Pose target = homePose();
    for (int i = 0; i < cycles; ++i) {
      tick += period;
      if (Clock::nowNs() > tick + period) {
        ++behind;
        tick = Clock::nowNs();
      }
      Clock::sleepUntilNs(tick);
      target.time_ns = Clock::nowNs();
      (void)(*server)->setTarget(target);
      EgmRobotMessage m;
      m.seqno = static_cast<std::uint32_t>(i + 1);
      m.has_pose = true;
      m.feedback_position_mm = target.position_mm;
      m.feedback_orientation = target.orientation;
      const std::size_t n = codec.encodeRobot(m, out);
      const auto t0 = Clock::nowNs();
      wake_max_us = std::max(wake_max_us, core::nsToUs(t0 - tick));
      robot->send({out.data(), n}, *to);
      bool got = false;
      while (!got && Clock::nowNs() < t0 + 100 * core::kNsPerMs) {
        net::SocketAddress from;
        if (robot->receive(in, from) >= 0) {
          got = true;
          break;
        }
        robot->waitReadable(1);
      }
      const auto t1 = Clock::nowNs();
      if (got) {
        reply_us.push_back(core::nsToUs(t1 - t0));
        if (t1 > tick + period) {
          ++late;
          late_reply_max_us = std::max(late_reply_max_us, core::nsToUs(t1 - t0));
        }
      } else {
        ++unanswered;
      }
    }
    state.SetIterationTime(seconds);
  }
  std::sort(reply_us.begin(), reply_us.end());
  auto pct = [&](double p) {
    return reply_us.empty() ? 0.0
                            : reply_us[std::min(reply_us.size() - 1,
                                                static_cast<std::size_t>(p * reply_us.size()))];
  };
  state.counters["p50_us"] = pct(0.50);
  state.counters["p99_us"] = pct(0.99);
  state.counters["max_us"] = reply_us.empty() ? 0.0 : reply_us.back();
  state.counters["unanswered"] = static_cast<double>(unanswered);
  state.counters["late_replies"] = static_cast<double>(late);
  state.counters["late_reply_max_us"] = late_reply_max_us;  // send -> receipt of the late ones
  state.counters["stand_in_wake_max_us"] = wake_max_us;
  state.counters["stand_in_fifo"] = fifo_granted ? 1.0 : 0.0;
  state.counters["stand_in_fell_behind"] = static_cast<double>(behind);
  state.counters["messages"] = static_cast<double>(reply_us.size() + unanswered);
  state.counters["server_max_reply_us"] = core::nsToUs((*server)->stats().max_reply_ns);
  const auto st = (*server)->stats();
  state.counters["realtime"] = st.realtime ? 1.0 : 0.0;
  // The server's own view: a reply for every message it read unless two were waiting at once.
  state.counters["server_received"] = static_cast<double>(st.received);
  state.counters["server_replied"] = static_cast<double>(st.replied);
  state.counters["server_superseded"] = static_cast<double>(st.superseded);
  if (fifo_granted) scheduleThisThread(0);  // the next benchmark in this process runs as usual
}
BENCHMARK(BM_Egm250HzReplyTime)
    ->ArgName("stand_in_fifo")
    ->Arg(0)
    ->Arg(1)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// The platform's own floor for the 250 Hz goal: the stand-in's schedule alone, no EGM. A
// SCHED_FIFO 30 thread sleeps to each 4 ms tick for PERISCOPE_EGM_BENCH_S seconds and records
// how late it woke. A wake more than a cycle late would make an EGM reply "late" however fast
// the server answers; on a virtual machine it is the host's scheduling of the vCPU, which no
// priority inside the guest changes.
void BM_FifoWakeLateness250Hz(benchmark::State& state) {
  const char* env = std::getenv("PERISCOPE_EGM_BENCH_S");
  const double seconds = env ? std::max(1.0, std::atof(env)) : 10.0;
  const bool fifo_granted = scheduleThisThread(30);
  std::vector<double> late_us;
  for (auto _ : state) {
    const auto period = 4 * core::kNsPerMs;
    const auto cycles = static_cast<int>(seconds * 250.0);
    late_us.reserve(static_cast<std::size_t>(cycles));
    auto tick = Clock::nowNs();
    for (int i = 0; i < cycles; ++i) {
      tick += period;
      Clock::sleepUntilNs(tick);
      const auto woke = Clock::nowNs();
      late_us.push_back(core::nsToUs(woke - tick));
      if (woke > tick + period) tick = woke;  // start afresh, as the stand-in does
    }
    state.SetIterationTime(seconds);
  }
  std::sort(late_us.begin(), late_us.end());
  const auto over = [&](double us) {
    return static_cast<double>(late_us.end() -
                               std::upper_bound(late_us.begin(), late_us.end(), us));
  };
  state.counters["p99_us"] = late_us[late_us.size() * 99 / 100];
  state.counters["max_us"] = late_us.back();
  state.counters["wakes_over_1ms"] = over(1000.0);
  state.counters["wakes_over_4ms"] = over(4000.0);
  state.counters["fifo"] = fifo_granted ? 1.0 : 0.0;
  if (fifo_granted) scheduleThisThread(0);
}
BENCHMARK(BM_FifoWakeLateness250Hz)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace periscope::robotlink
