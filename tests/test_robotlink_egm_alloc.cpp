// tests/test_robotlink_egm_alloc.cpp — the EGM reply path allocates nothing per message: this
// binary replaces malloc and friends (operator new goes through them) with a counting hook,
// and counts what the reply thread ("egm-reply") allocates over thousands of robot messages of
// every shape after warm-up, with robot_state rows recorded, targets, holds and echoes.
#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "core/telemetry.h"
#include "egm/proto/egm.pb.h"
#include "robotlink/egm/udp_link.h"
#include "robotlink/egm_codec.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/robot_telemetry.h"
#include "robotlink/src/socket_address.h"

// Last: its definitions must follow the library declarations of malloc and friends.
#include "malloc_hook.h"

// ---- the counting hook: glibc's own allocator underneath, every thread, counted by name ----
namespace {

std::atomic<std::uint64_t> g_reply_thread_allocations{0};

// The reply thread names itself at start; the name is read per allocation (one prctl), so a
// thread renamed after its first allocation is still told apart correctly.
}  // namespace

void periscope::test::countAllocation() {
  char name[16] = {};
  if (::prctl(PR_GET_NAME, name) == 0 && std::strcmp(name, "egm-reply") == 0)
    g_reply_thread_allocations.fetch_add(1, std::memory_order_relaxed);
}

namespace periscope::robotlink {
namespace {

using core::Clock;

core::Pose startPose() {
  JointsRad q;
  const std::array<double, 6> deg{0, 0, 0, 0, -80, -180};
  for (std::size_t i = 0; i < 6; ++i) q[i] = core::degToRad(deg[i]);
  return core::Pose::fromTransform(irb140Forward(q), Clock::nowNs());
}

// Every shape the reply thread handles: full messages (joints, pose, time, planned, states),
// pose only, joints only (answered only with a fresh target), malformed and foreign datagrams.
struct Datagram {
  std::vector<std::uint8_t> bytes;
  bool foreign = false;
  bool accepted = true;
};

std::vector<Datagram> robotTraffic(std::uint32_t first_seqno, int count) {
  EgmCodec codec;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  std::vector<Datagram> out;
  const core::Pose p0 = startPose();
  for (int i = 0; i < count; ++i) {
    EgmRobotMessage m;
    m.seqno = first_seqno + static_cast<std::uint32_t>(i);
    m.tm_ms = m.seqno * 4;
    m.has_pose = i % 7 != 3;
    m.feedback_position_mm = p0.position_mm + Eigen::Vector3d(0.01 * (i % 50), 0, 0);
    m.feedback_orientation = p0.orientation;
    m.has_joints = i % 2 == 0 || !m.has_pose;
    m.feedback_joints_rad = {0, 0, 0, 0, -1.3, -3.1};
    m.robot_time_ns = static_cast<std::int64_t>(m.seqno) * 4'000'000;
    m.has_planned_pose = i % 3 == 0;
    m.planned_position_mm = m.feedback_position_mm;
    m.planned_orientation = m.feedback_orientation;
    m.motor_state = EgmMotorState::kOn;
    m.mci_state = EgmMciState::kRunning;
    m.rapid_state = EgmRapidState::kRunning;
    Datagram d;
    const std::size_t n = codec.encodeRobot(m, buf);
    d.bytes.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    // Fields this schema does not know (a newer RobotWare's): a varint and a nested message.
    if (i % 11 == 5) d.bytes.insert(d.bytes.end(), {0x78, 0x01, 0x62, 0x03, 0x09, 0x01, 0x02});
    out.push_back(std::move(d));
  }
  return out;
}

TEST(EgmReplyPath, AllocatesNothingPerMessageAfterWarmUp) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("periscope_test_egm_alloc_" + std::to_string(::getpid()));
  auto writer = core::TelemetryWriter::open(dir);
  ASSERT_TRUE(writer) << writer.error().message;
  auto robot_state = (*writer)->addStream<RobotStateRecord>("robot_state");
  ASSERT_TRUE(robot_state);

  EgmServerOptions so;
  so.port = 0;
  so.robot_address = "127.0.0.1";
  so.target_timeout_ms = 40;
  auto server = EgmSensorServer::start(so, *robot_state);
  ASSERT_TRUE(server) << server.error().message;
  auto robot = udp::Socket::bind("127.0.0.1", 0);
  auto intruder = udp::Socket::bind("127.0.0.2", 0);  // loopback, but not the controller
  auto to = net::SocketAddress::numeric("127.0.0.1", (*server)->port());
  ASSERT_TRUE(robot && intruder && to);

  constexpr int kWarmUp = 300, kMeasured = 4000;
  std::vector<Datagram> traffic = robotTraffic(1, kWarmUp + kMeasured);
  // Hostile datagrams among them, from the first warm-up rounds on (their one-time log line,
  // the foreign warning, belongs to warm-up): junk, an empty message, a foreign sender.
  for (std::size_t i = 10; i < traffic.size(); i += 37) {
    Datagram junk;
    junk.bytes = {0x0a, 0x02, 0x08};  // a truncated header
    junk.accepted = false;
    Datagram foreign = traffic[i];
    foreign.foreign = true;
    foreign.accepted = false;
    traffic.insert(traffic.begin() + static_cast<std::ptrdiff_t>(i), {junk, foreign});
    i += 2;
  }
  const std::size_t warm_up_end = kWarmUp;  // about 285 messages and 15 junk+foreign pairs

  std::array<std::uint8_t, kEgmMaxMessageBytes> in{};
  net::SocketAddress from;
  core::Pose target = startPose();
  std::uint64_t allocations_at_measure_start = 0;
  int answered = 0;
  for (std::size_t i = 0; i < traffic.size(); ++i) {
    if (i == warm_up_end) allocations_at_measure_start = g_reply_thread_allocations.load();
    // Targets, holds and stale targets (echoes) in turn, from this thread.
    switch ((i / 50) % 3) {
      case 0:
        target.time_ns = Clock::nowNs();
        ASSERT_TRUE((*server)->setTarget(target).ok());
        break;
      case 1:
        if (i % 50 == 0) (*server)->requestHold();
        break;
      default:
        if (i % 50 == 0) {
          target.time_ns = Clock::nowNs() - 1000 * core::kNsPerMs;  // stale: echo the robot
          ASSERT_TRUE((*server)->setTarget(target).ok());
        }
    }
    const Datagram& d = traffic[i];
    const auto received = (*server)->stats().received;
    ASSERT_TRUE((d.foreign ? *intruder : *robot).send(d.bytes, *to));
    // One at a time, so none is superseded and every message goes through the whole path. An
    // accepted message is done once its feedback is published (after the reply, if any).
    const auto until = Clock::nowNs() + 5 * core::kNsPerS;
    EgmFeedback fb;
    bool done = false;
    while (!done && Clock::nowNs() < until) {
      done = d.accepted ? (*server)->takeFeedback(fb) : (*server)->stats().received > received;
      if (!done) std::this_thread::yield();
    }
    ASSERT_TRUE(done) << "datagram " << i << " was never handled";
    while (robot->receive(in, from) > 0) ++answered;
  }
  const auto until = Clock::nowNs() + 2 * core::kNsPerS;
  while (answered < static_cast<int>((*server)->stats().replied) && Clock::nowNs() < until)
    if (robot->waitReadable(10) && robot->receive(in, from) > 0) ++answered;
  const std::uint64_t measured = g_reply_thread_allocations.load() - allocations_at_measure_start;
  const auto st = (*server)->stats();

  // The hook sees the reply thread at all: its first messages grow the reused protobuf
  // messages (and the one foreign warning formats a line).
  EXPECT_GT(allocations_at_measure_start, 0u) << "the counting hook never saw the reply thread";
  EXPECT_EQ(measured, 0u) << "the reply thread allocated " << measured << " times over "
                          << traffic.size() - warm_up_end << " datagrams after warm-up";
  // Every path ran: targets, holds, echoes, rejects, foreign drops. (A joints-only message is
  // not answered while a hold has latched nothing or the target is stale: nothing safe to say.)
  EXPECT_EQ(static_cast<std::uint64_t>(answered), st.replied);
  EXPECT_GT(answered, kMeasured / 2);
  EXPECT_GT(st.holds, 100u);
  EXPECT_GT(st.echoed, 100u);
  EXPECT_GT(st.rejected, 50u);
  EXPECT_GT(st.foreign, 50u);
  EXPECT_EQ(st.superseded, 0u);
  std::printf(
      "reply thread: %llu allocations in warm-up, %llu over %zu datagrams after it "
      "(%d replies, %llu holds, %llu echoes, %llu rejected, %llu foreign)\n",
      static_cast<unsigned long long>(allocations_at_measure_start),
      static_cast<unsigned long long>(measured), traffic.size() - warm_up_end, answered,
      static_cast<unsigned long long>(st.holds), static_cast<unsigned long long>(st.echoed),
      static_cast<unsigned long long>(st.rejected), static_cast<unsigned long long>(st.foreign));
  server->reset();
  writer->reset();
  std::filesystem::remove_all(dir);
}

// Leaving out unknown fields before the parse must not change what is accepted or decoded:
// checked against protobuf's own parse of the same bytes, with unknown fields at two depths
// and every truncation of each message.
TEST(EgmCodec, DecodesLikeProtobufWithUnknownFieldsAndTruncations) {
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> mm(-500, 500), deg(-170, 170);
  EgmCodec codec;
  int compared = 0, truncations = 0;
  for (int k = 0; k < 300; ++k) {
    abb::egm::EgmRobot m;
    m.mutable_header()->set_seqno(static_cast<std::uint32_t>(k + 1));
    m.mutable_header()->set_tm(static_cast<std::uint32_t>(k * 4));
    auto* fb = m.mutable_feedback();
    for (int j = 0; j < 6; ++j) fb->mutable_joints()->add_joints(deg(rng));
    auto* c = fb->mutable_cartesian();
    c->mutable_pos()->set_x(mm(rng));
    c->mutable_pos()->set_y(mm(rng));
    c->mutable_pos()->set_z(mm(rng) + 600);
    c->mutable_orient()->set_u0(0);
    c->mutable_orient()->set_u1(0);
    c->mutable_orient()->set_u2(1);
    c->mutable_orient()->set_u3(0);
    m.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
    // Unknown fields (a newer schema's): top level, and inside feedBack and its cartesian.
    auto* top = m.GetReflection()->MutableUnknownFields(&m);
    if (k % 2 == 0) top->AddVarint(15, static_cast<std::uint64_t>(k));
    if (k % 3 == 0) top->AddLengthDelimited(12, std::string(static_cast<std::size_t>(k % 40), 'r'));
    if (k % 5 == 0) fb->GetReflection()->MutableUnknownFields(fb)->AddFixed64(20, 42);
    if (k % 7 == 0) c->GetReflection()->MutableUnknownFields(c)->AddFixed32(9, 7);
    std::string bytes;
    ASSERT_TRUE(m.SerializeToString(&bytes));
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    const auto d = codec.decodeRobot({data, bytes.size()});
    ASSERT_TRUE(d.ok()) << k << ": " << core::toError(d.error).message;
    EXPECT_EQ(d.value.seqno, m.header().seqno());
    EXPECT_DOUBLE_EQ(d.value.feedback_position_mm.x(), c->pos().x());
    EXPECT_DOUBLE_EQ(d.value.feedback_position_mm.z(), c->pos().z());
    EXPECT_NEAR(d.value.feedback_joints_rad[3], fb->joints().joints(3) * M_PI / 180.0, 1e-12);
    EXPECT_EQ(d.value.rapid_state, EgmRapidState::kRunning);
    ++compared;
    for (std::size_t cut = 1; cut < bytes.size(); cut += 1 + k % 3) {
      abb::egm::EgmRobot ref;
      const bool pb_ok = ref.ParsePartialFromArray(data, static_cast<int>(cut));
      const auto t = codec.decodeRobot({data, cut});
      EXPECT_EQ(pb_ok, t.error.reason != EgmReject::kParse) << "message " << k << " cut at " << cut;
      ++truncations;
    }
  }
  EXPECT_EQ(compared, 300);
  EXPECT_GT(truncations, 10000);
}

}  // namespace
}  // namespace periscope::robotlink
