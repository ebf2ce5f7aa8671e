// tests/test_robotlink_protocols.cpp — RAPID-socket and EGM codecs, sessions, the virtual
// controller, and the fault cases (restart, no reply, EGM loss and reordering).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <thread>
#include <type_traits>

#include "core/clock.h"
#include "egm/proto/egm.pb.h"
#include "robotlink/egm/udp_link.h"
#include "robotlink/egm_codec.h"
#include "robotlink/egm_sensor_server.h"
#include "robotlink/irb140_kinematics.h"
#include "robotlink/movel_model.h"
#include "robotlink/rapid/tcp_link.h"
#include "robotlink/rapid_client.h"
#include "robotlink/rapid_message.h"
#include "robotlink/robot_link.h"
#include "robotlink/robot_telemetry.h"
#include "robotlink/src/egm_sequence.h"
#include "robotlink/virtual_controller.h"
#include "test_support.h"

extern char** environ;

namespace periscope::robotlink {
namespace {

using core::Clock;

bool waitFor(const std::function<bool()>& pred, int timeout_ms = 5000) {
  return test::waitUntil(pred, std::chrono::milliseconds(timeout_ms));
}

struct Vector {
  std::string expect;   // "accept" or "reject:<token>"
  std::string message;  // with the real '\n'
  std::string raw;      // as written in the file
  std::string note;
};

std::vector<Vector> loadVectors() {
  std::ifstream in(std::string(PERISCOPE_SOURCE_DIR) + "/docs/protocol_vectors.tsv");
  std::vector<Vector> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    Vector v;
    std::getline(ss, v.expect, '\t');
    std::getline(ss, v.raw, '\t');
    std::getline(ss, v.note);
    v.message = v.raw;
    for (std::size_t p; (p = v.message.find("\\n")) != std::string::npos;)
      v.message.replace(p, 2, 1, '\n');  // a char, not "\n": GCC bug 105329's false -Wrestrict
    out.push_back(v);
  }
  return out;
}

core::Pose startPose() {
  JointsRad q;
  const std::array<double, 6> deg{0, 0, 0, 0, -80, -180};
  for (std::size_t i = 0; i < 6; ++i) q[i] = core::degToRad(deg[i]);
  return core::Pose::fromTransform(irb140Forward(q), Clock::nowNs());
}

core::Pose offsetPose(double dx, double dy, double dz) {
  core::Pose p = startPose();
  p.position_mm += Eigen::Vector3d(dx, dy, dz);
  p.time_ns = Clock::nowNs();
  return p;
}

// ---------------------------------------------------------------- RAPID codec

TEST(RapidCodec, SharedVectorsDecodeAsDocumented) {
  const auto vectors = loadVectors();
  ASSERT_GE(vectors.size(), 20u) << "docs/protocol_vectors.tsv missing or short";
  for (const auto& v : vectors) {
    const auto d = decodeCommand(std::span<const char>(v.message.data(), v.message.size()));
    if (v.expect == "accept") {
      EXPECT_TRUE(d.ok()) << v.note << ": " << toError(d.error).message;
      EXPECT_LE(v.message.size(), kRapidMaxMessageChars) << v.note;
    } else if (v.expect == "reject:workspace") {
      ASSERT_TRUE(d.ok()) << v.note;
      EXPECT_FALSE(insideWorkspace(d.value.position_mm, WorkspaceBox{})) << v.note;
    } else {
      ASSERT_EQ(v.expect.rfind("reject:", 0), 0u) << v.expect;
      EXPECT_FALSE(d.ok()) << v.note;
      EXPECT_EQ(rejectReasonToken(d.error.reason), v.expect.substr(7))
          << v.note << ": " << d.error.detail;
    }
  }
}

TEST(RapidCodec, ProtocolDocQuotesTheSameVectors) {
  std::ifstream in(std::string(PERISCOPE_SOURCE_DIR) + "/docs/protocol.md");
  ASSERT_TRUE(in) << "docs/protocol.md missing";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  int quoted = 0;
  for (const auto& v : loadVectors()) {
    if (v.raw.empty()) continue;
    const std::string shown = v.raw.substr(
        0, v.raw.size() >= 2 && v.raw.ends_with("\\n") ? v.raw.size() - 2 : v.raw.size());
    if (doc.find(shown) != std::string::npos) ++quoted;
  }
  EXPECT_GE(quoted, 10) << "docs/protocol.md should quote the vectors in docs/protocol_vectors.tsv";
}

TEST(RapidCodec, EncodesTheDocumentedBytes) {
  RapidCommand c;
  c.seq = 42;
  c.position_mm = {515.0, -12.5, 712.0};
  c.orientation = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  RapidBuffer buf;
  const std::size_t n = encodeCommand(c, buf);
  EXPECT_EQ(std::string(buf.data(), n),
            "P,42,515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,204\n");
  RapidCommand h;
  h.kind = RapidCommand::Kind::kHold;
  h.seq = 7;
  EXPECT_EQ(std::string(buf.data(), encodeCommand(h, buf)), "H,7,215\n");
}

TEST(RapidCodec, RandomPosesRoundTripWithinWirePrecision) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-9999.9, 9999.9), comp(-1.0, 1.0);
  RapidBuffer buf;
  for (int i = 0; i < 2000; ++i) {
    RapidCommand c;
    c.seq = static_cast<std::uint32_t>(rng());
    c.position_mm = {pos(rng), pos(rng), pos(rng)};
    c.orientation = Eigen::Quaterniond(comp(rng), comp(rng), comp(rng), comp(rng)).normalized();
    const std::size_t n = encodeCommand(c, buf);
    ASSERT_LE(n, kRapidMaxMessageChars);
    const auto d = decodeCommand({buf.data(), n});
    ASSERT_TRUE(d.ok()) << std::string(buf.data(), n) << toError(d.error).message;
    EXPECT_EQ(d.value.seq, c.seq % kRapidSeqModulo);
    EXPECT_LE((d.value.position_mm - c.position_mm).cwiseAbs().maxCoeff(), 0.05 + 1e-9);
    EXPECT_LT(core::angularDistanceRad(d.value.orientation, c.orientation), 1e-4);
  }
}

TEST(RapidCodec, RepliesRoundTripAndRejectBadOnes) {
  RapidBuffer buf;
  RapidReply ack{RapidReply::Kind::kAck, 12, kRapidStateMoving, RapidReject::kNone};
  auto d = decodeReply({buf.data(), encodeReply(ack, buf)});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value.kind, RapidReply::Kind::kAck);
  EXPECT_EQ(d.value.seq, 12u);
  EXPECT_EQ(d.value.state_code, kRapidStateMoving);
  for (int r = 1; r <= static_cast<int>(RapidReject::kLast); ++r) {
    RapidReply rej{RapidReply::Kind::kReject, 3, 0, static_cast<RapidReject>(r)};
    const std::size_t n = encodeReply(rej, buf);
    auto dr = decodeReply({buf.data(), n});
    ASSERT_TRUE(dr.ok()) << std::string(buf.data(), n);
    EXPECT_EQ(dr.value.reason, static_cast<RapidReject>(r));
  }
  const std::string bad = "A,1,x,000\n";
  EXPECT_FALSE(decodeReply({bad.data(), bad.size()}).ok());
  const std::string unknown_reason = "R,1,bogus,";
  std::string line =
      unknown_reason + std::to_string(rapidChecksum(unknown_reason) + 1000).substr(1) + "\n";
  EXPECT_EQ(decodeReply({line.data(), line.size()}).error.reason, RapidReject::kBadType);
}

// `body` (everything before the checksum, ending in ',') with its checksum and '\n'.
std::string framed(const std::string& body) {
  char sum[8];
  std::snprintf(sum, sizeof sum, "%03u\n", rapidChecksum(body));
  return body + sum;
}

RapidDecoded<RapidReply> decodeReplyLine(const std::string& line) {
  return decodeReply({line.data(), line.size()});
}

TEST(RapidCodec, SeqIsNewerModuloTheWireRangeAndSessionRejectsAreNamed) {
  EXPECT_TRUE(rapidSeqIsNewer(2, 1));
  EXPECT_FALSE(rapidSeqIsNewer(1, 1));
  EXPECT_FALSE(rapidSeqIsNewer(1, 2));
  EXPECT_TRUE(rapidSeqIsNewer(0, 999'999));  // the wrap is the next one
  EXPECT_TRUE(rapidSeqIsNewer(3, 999'998));
  EXPECT_FALSE(rapidSeqIsNewer(999'998, 3));  // behind across the wrap
  EXPECT_FALSE(rapidSeqIsNewer(500'001, 1));  // more than half the range ahead: behind
  EXPECT_EQ(rejectReasonToken(RapidReject::kDuplicate), "duplicate");
  EXPECT_EQ(rejectReasonToken(RapidReject::kBusy), "busy");
  EXPECT_EQ(rejectReasonToken(RapidReject::kNotAllowed), "client");
  EXPECT_TRUE(rapidRejectEndsSession(RapidReject::kBusy));
  EXPECT_TRUE(rapidRejectEndsSession(RapidReject::kNotAllowed));
  EXPECT_FALSE(rapidRejectEndsSession(RapidReject::kDuplicate));
  EXPECT_FALSE(rapidRejectMeansDamaged(RapidReject::kDuplicate));
}

TEST(RapidCodec, AckCarriesTheMeasuredPoseAndTheOldAckStillDecodes) {
  RapidReply ack;
  ack.seq = 42;
  ack.state_code = kRapidStateMoving;
  ack.has_pose = true;
  ack.position_mm = {515.0, -12.5, 712.0};
  ack.orientation = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  RapidBuffer buf;
  const std::string line(buf.data(), encodeReply(ack, buf));
  EXPECT_EQ(line, framed("A,42,1,515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,"));
  {
    std::ifstream in(std::string(PERISCOPE_SOURCE_DIR) + "/docs/protocol.md");
    const std::string doc((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(doc.find(line.substr(0, line.size() - 1)), std::string::npos)
        << "docs/protocol.md should quote " << line;
    const std::string old_ack = framed("A,42,1,");
    EXPECT_NE(doc.find(old_ack.substr(0, old_ack.size() - 1)), std::string::npos)
        << "docs/protocol.md should quote " << old_ack;
  }
  auto d = decodeReplyLine(line);
  ASSERT_TRUE(d.ok()) << toError(d.error).message;
  EXPECT_TRUE(d.value.has_pose);
  EXPECT_EQ(d.value.seq, 42u);
  EXPECT_EQ(d.value.state_code, kRapidStateMoving);
  EXPECT_LT((d.value.position_mm - ack.position_mm).norm(), 1e-9);
  EXPECT_LT(core::angularDistanceRad(d.value.orientation, ack.orientation), 1e-9);
  // A controller running the older module: the 3-field ack, accepted, without a pose.
  d = decodeReplyLine(framed("A,42,1,"));
  ASSERT_TRUE(d.ok()) << toError(d.error).message;
  EXPECT_FALSE(d.value.has_pose);
  EXPECT_EQ(d.value.state_code, kRapidStateMoving);
  // The longest ack the wire allows fits RAPID's 80 characters.
  ack.seq = kRapidSeqModulo - 1;
  ack.state_code = kRapidMaxPoseAckState;
  ack.position_mm = Eigen::Vector3d::Constant(-kRapidMaxAbsPosition_mm);
  ack.orientation = Eigen::Quaterniond(-0.5, -0.5, -0.5, -0.5);
  const std::size_t n = encodeReply(ack, buf);
  EXPECT_LE(n, kRapidMaxMessageChars);
  EXPECT_TRUE(decodeReply({buf.data(), n}).ok()) << std::string(buf.data(), n);
}

TEST(RapidCodec, RandomPoseAcksRoundTripWithinWirePrecision) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-9999.9, 9999.9), comp(-1.0, 1.0);
  std::uniform_int_distribution<int> state(0, kRapidMaxPoseAckState);
  RapidBuffer buf;
  for (int i = 0; i < 2000; ++i) {
    RapidReply a;
    a.seq = static_cast<std::uint32_t>(rng());
    a.state_code = state(rng);
    a.has_pose = true;
    a.position_mm = {pos(rng), pos(rng), pos(rng)};
    a.orientation = Eigen::Quaterniond(comp(rng), comp(rng), comp(rng), comp(rng)).normalized();
    const std::size_t n = encodeReply(a, buf);
    ASSERT_LE(n, kRapidMaxMessageChars);
    const auto d = decodeReply({buf.data(), n});
    ASSERT_TRUE(d.ok()) << std::string(buf.data(), n) << toError(d.error).message;
    ASSERT_TRUE(d.value.has_pose);
    EXPECT_EQ(d.value.seq, a.seq % kRapidSeqModulo);
    EXPECT_EQ(d.value.state_code, a.state_code);
    EXPECT_LE((d.value.position_mm - a.position_mm).cwiseAbs().maxCoeff(), 0.05 + 1e-9);
    EXPECT_LT(core::angularDistanceRad(d.value.orientation, a.orientation), 1e-4);
  }
}

// Each ack with damaged framing is refused with the reason that names what is wrong; one whose
// framing is sound but whose pose is unusable is taken for its seq and state without the pose.
TEST(RapidCodec, HostileAcksAreRejectedWithTheirReason) {
  const std::string pose = "515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,";
  const std::string good = framed("A,7,0," + pose);
  ASSERT_TRUE(decodeReplyLine(good).ok());
  std::string bad_sum = good;
  bad_sum[bad_sum.size() - 2] = bad_sum[bad_sum.size() - 2] == '9' ? '0' : '9';
  const std::string long_line = framed("A,7,0," + std::string(70, '1') + "," + pose);
  struct Case {
    std::string line;
    RapidReject reason;
    const char* note;
  };
  const std::vector<Case> cases = {
      {long_line, RapidReject::kTooLong, "longer than 80 characters"},
      {bad_sum, RapidReject::kBadChecksum, "checksum off by some"},
      {good.substr(0, good.size() - 1), RapidReject::kTruncated, "no terminator"},
      {framed("A,7,100000," + pose), RapidReject::kOutOfRange, "six-digit state beside a pose"},
      {framed("A,7,0,515.0,x,712.0,0.50000,-0.50000,0.50000,-0.50000,"), RapidReject::kBadNumber,
       "position not a number"},
      {framed("A,7,0,515.0,,712.0,0.50000,-0.50000,0.50000,-0.50000,"), RapidReject::kBadNumber,
       "empty field"},
      {framed("A,7,0,515.0,-12.5,712.0,"), RapidReject::kFieldCount, "half a pose"},
      {framed("A,7,0,1," + pose), RapidReject::kFieldCount, "one field too many"},
      {framed("R,7,checksum," + pose), RapidReject::kFieldCount, "a reject with a pose"},
      {framed("A,7,-1," + pose), RapidReject::kBadNumber, "negative state"},
  };
  for (const auto& c : cases) {
    const auto d = decodeReplyLine(c.line);
    EXPECT_FALSE(d.ok()) << c.note;
    EXPECT_EQ(d.error.reason, c.reason) << c.note << ": " << d.error.detail;
    EXPECT_NE(std::string_view(d.error.detail), "") << c.note;
  }
  const std::vector<Case> pose_drops = {
      {framed("A,7,1,nan,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,"), RapidReject::kNotFinite,
       "NaN position"},
      {framed("A,7,1,515.0,-12.5,712.0,inf,-0.50000,0.50000,-0.50000,"), RapidReject::kNotFinite,
       "infinite quaternion"},
      {framed("A,7,1,515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.51000,"),
       RapidReject::kQuaternionNorm, "|q| 1.005"},
      {framed("A,7,1,515.0,-12.5,712.0,0.00000,0.00000,0.00000,0.00000,"),
       RapidReject::kQuaternionNorm, "zero quaternion"},
      {framed("A,7,1,10000.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,"),
       RapidReject::kOutOfRange, "position beyond the wire range"},
  };
  for (const auto& c : pose_drops) {
    const auto d = decodeReplyLine(c.line);
    ASSERT_TRUE(d.ok()) << c.note << ": " << toError(d.error).message;
    EXPECT_EQ(d.value.kind, RapidReply::Kind::kAck) << c.note;
    EXPECT_EQ(d.value.seq, 7u) << c.note;
    EXPECT_EQ(d.value.state_code, kRapidStateMoving) << c.note;
    EXPECT_FALSE(d.value.has_pose) << c.note;
    EXPECT_EQ(d.value.pose_error.reason, c.reason) << c.note << ": " << d.value.pose_error.detail;
    EXPECT_NE(std::string_view(d.value.pose_error.detail), "") << c.note;
    EXPECT_TRUE(d.value.position_mm.allFinite()) << c.note;
  }
  EXPECT_FALSE(decodeReplyLine(good).value.pose_error.rejected());
}

TEST(TcpLink, LineReaderSplitsJoinedAndOverlongLines) {
  auto listener = tcp::listen("127.0.0.1", 0);
  ASSERT_TRUE(listener) << listener.error().message;
  auto client = tcp::connect("127.0.0.1", tcp::localPort(*listener), 1000);
  ASSERT_TRUE(client) << client.error().message;
  auto server = tcp::accept(*listener, 2000);
  ASSERT_TRUE(server && server->valid());
  const std::string joined = "H,1,214\nH,2,215\n" + std::string(100, 'x') + "\nH,3,216\n";
  ASSERT_TRUE(tcp::sendAll(*client, joined));
  tcp::LineReader reader;
  std::vector<std::string> lines;
  while (lines.size() < 4 && reader.next(*server, 2000) == tcp::LineReader::Event::kLine)
    lines.emplace_back(reader.line().data(), reader.line().size());
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "H,1,214\n");
  EXPECT_EQ(lines[1], "H,2,215\n");
  EXPECT_EQ(decodeCommand({lines[2].data(), lines[2].size()}).error.reason, RapidReject::kTooLong);
  EXPECT_EQ(lines[3], "H,3,216\n");
}

// ---------------------------------------------------------------- small pieces

TEST(EgmSequence, ClassifiesNextGapStaleAndSessions) {
  EgmSeqTracker t;
  std::uint32_t missed = 0;
  const core::TimestampNs t0 = 1'000'000'000;
  EXPECT_EQ(t.observe(10, t0, missed), EgmSeqVerdict::kNewSession);
  EXPECT_EQ(t.observe(11, t0 + 4, missed), EgmSeqVerdict::kNext);
  EXPECT_EQ(t.observe(14, t0 + 8, missed), EgmSeqVerdict::kGap);
  EXPECT_EQ(missed, 2u);
  EXPECT_EQ(t.observe(13, t0 + 9, missed), EgmSeqVerdict::kStale);       // reordered
  EXPECT_EQ(t.observe(14, t0 + 9, missed), EgmSeqVerdict::kStale);       // duplicate
  EXPECT_EQ(t.observe(0, t0 + 10, missed), EgmSeqVerdict::kNewSession);  // EGM restarted at 0
  EXPECT_EQ(t.observe(8, t0 + 11, missed), EgmSeqVerdict::kGap);         // kMaxGap ahead: 7 lost
  EXPECT_EQ(missed, 7u);
  // More than a few cycles ahead or behind: a new session, never "the rest is stale".
  EXPECT_EQ(t.observe(5000, t0 + 11, missed), EgmSeqVerdict::kNewSession);
  EXPECT_EQ(t.observe(4991, t0 + 11, missed), EgmSeqVerdict::kNewSession);  // 9 behind
  EXPECT_EQ(t.observe(4984, t0 + 11, missed), EgmSeqVerdict::kStale);       // 7 behind
  EXPECT_EQ(t.observe(1, t0 + 12, missed), EgmSeqVerdict::kNewSession);     // robot restarted EGM
  EXPECT_EQ(t.observe(2, t0 + 2 * core::kNsPerS, missed), EgmSeqVerdict::kNewSession);  // silence
  EgmSeqTracker w;
  EXPECT_EQ(w.observe(0xFFFFFFFFu, t0, missed), EgmSeqVerdict::kNewSession);
  EXPECT_EQ(w.observe(0, t0 + 1, missed), EgmSeqVerdict::kNext);  // wraps
}

TEST(MoveLModel, DurationsStayInTheThesisRange) {
  const MoveLModel m;
  const core::Pose a = startPose();
  EXPECT_DOUBLE_EQ(moveLDurationMs(m, a, a), 61.0);
  core::Pose far = a;
  far.position_mm.x() += 500;
  EXPECT_DOUBLE_EQ(moveLDurationMs(m, a, far), 209.0);
  core::Pose step = a;
  step.position_mm.y() += 15;  // a typical head-tracking step
  step.orientation =
      step.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitZ()));
  const double ms = moveLDurationMs(m, a, step);
  EXPECT_GT(ms, 100.0);
  EXPECT_LT(ms, 150.0);
  EXPECT_DOUBLE_EQ(moveLProgress(0.0), 0.0);
  EXPECT_DOUBLE_EQ(moveLProgress(1.0), 1.0);
  EXPECT_DOUBLE_EQ(moveLProgress(0.5), 0.5);
}

TEST(MoveLModel, ZoneNamesMapToTheirTcpRadius) {
  EXPECT_EQ(zoneRadiusMm("fine"), 0.0);
  EXPECT_EQ(zoneRadiusMm("z0"), 0.3);
  EXPECT_EQ(zoneRadiusMm("z10"), 10.0);
  EXPECT_EQ(zoneRadiusMm("z200"), 200.0);
  EXPECT_FALSE(zoneRadiusMm("z7"));  // not predefined
  EXPECT_FALSE(zoneRadiusMm("z10x"));
  EXPECT_FALSE(zoneRadiusMm("10"));
  EXPECT_FALSE(zoneRadiusMm(""));
}

// fine waits for the move to end; z10 skips the settle, starts the next move inside the zone
// (never wider than half the move) but not before the move loop's WaitTime.
TEST(MoveLModel, FlyByZoneEndsMovesEarlyAndSkipsTheSettle) {
  MoveLModel fine;
  MoveLModel z10 = fine;
  z10.zone_mm = *zoneRadiusMm("z10");
  const core::Pose a = startPose();
  core::Pose b = a;
  b.position_mm.x() += 40;  // 61 + 100 ms in fine
  EXPECT_DOUBLE_EQ(moveLDurationMs(fine, a, b), 161.0);
  EXPECT_DOUBLE_EQ(moveLDurationMs(z10, a, b), 100.0);  // no settle
  EXPECT_DOUBLE_EQ(moveLDurationMs(z10, a, a), 61.0);   // the measured floor stays

  core::Pose near = a;
  near.position_mm.x() += 35;  // 5 mm short of b: inside z10
  core::Pose far = a;
  far.position_mm.x() += 20;  // 20 mm short: outside
  EXPECT_FALSE(moveLMayStartNext(fine, false, 500, a, b, near));
  EXPECT_TRUE(moveLMayStartNext(fine, true, 0, a, b, b));
  EXPECT_TRUE(moveLMayStartNext(z10, false, 120, a, b, near));
  EXPECT_FALSE(moveLMayStartNext(z10, false, 120, a, b, far));
  EXPECT_FALSE(moveLMayStartNext(z10, false, 50, a, b, near)) << "before the WaitTime";
  EXPECT_FALSE(moveLMayStartNext(z10, true, 50, a, b, b)) << "done, but before the WaitTime";
  EXPECT_TRUE(moveLMayStartNext(z10, true, 100, a, b, b));
  // A 6 mm move: the zone shrinks to 3 mm, so 5 mm short is still outside it.
  core::Pose c = a;
  c.position_mm.x() += 6;
  core::Pose one = a;
  one.position_mm.x() += 1;
  core::Pose four = a;
  four.position_mm.x() += 4;
  EXPECT_FALSE(moveLMayStartNext(z10, false, 150, a, c, one));
  EXPECT_TRUE(moveLMayStartNext(z10, false, 150, a, c, four));
}

TEST(EgmCodec, RobotMessageRoundTripsWithWireUnits) {
  EgmCodec codec;
  EgmRobotMessage m;
  m.seqno = 77;
  m.tm_ms = 1234;
  m.has_joints = true;
  m.feedback_joints_rad = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
  m.has_pose = true;
  m.feedback_position_mm = {460.27, 0.0, 768.52};
  m.feedback_orientation = Eigen::Quaterniond(0.70710678, 0, 0.70710678, 0);
  m.robot_time_ns = 12'345'678'000;
  m.rapid_state = EgmRapidState::kRunning;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  const std::size_t n = codec.encodeRobot(m, buf);
  ASSERT_GT(n, 0u);
  // The wire carries degrees: read it back with the plain protobuf classes.
  abb::egm::EgmRobot raw;
  ASSERT_TRUE(raw.ParseFromArray(buf.data(), static_cast<int>(n)));
  EXPECT_EQ(raw.header().seqno(), 77u);
  EXPECT_NEAR(raw.feedback().joints().joints(4), 0.5 * 180.0 / core::kPi, 1e-9);
  EXPECT_EQ(raw.feedback().time().sec(), 12u);
  EXPECT_EQ(raw.feedback().time().usec(), 345678u);
  const auto d = codec.decodeRobot({buf.data(), n});
  ASSERT_TRUE(d.ok()) << core::toError(d.error).message;
  EXPECT_EQ(d.value.seqno, 77u);
  EXPECT_NEAR(d.value.feedback_joints_rad[5], -0.6, 1e-12);
  EXPECT_NEAR((d.value.feedback_position_mm - m.feedback_position_mm).norm(), 0.0, 1e-9);
  EXPECT_EQ(d.value.robot_time_ns, 12'345'678'000);
  EXPECT_EQ(d.value.rapid_state, EgmRapidState::kRunning);
}

TEST(EgmCodec, SensorMessageUsesAbbFieldsAndUnits) {
  EgmCodec codec;
  EgmSensorMessage s;
  s.seqno = 5;
  s.tm_ms = 20;
  s.position_mm = {500, 10, 700};
  s.orientation = Eigen::Quaterniond(0, 0, 1, 0);
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  const std::size_t n = codec.encodeSensor(s, buf);
  ASSERT_GT(n, 0u);
  abb::egm::EgmSensor raw;
  ASSERT_TRUE(raw.ParseFromArray(buf.data(), static_cast<int>(n)));
  EXPECT_EQ(raw.header().mtype(), abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  EXPECT_DOUBLE_EQ(raw.planned().cartesian().pos().y(), 10.0);
  EXPECT_DOUBLE_EQ(raw.planned().cartesian().orient().u2(), 1.0);  // u0 = w
  // Field numbers on the wire: EgmSensor.header = 1 (tag 0x0A), planned = 2 (tag 0x12).
  EXPECT_EQ(buf[0], 0x0A);
  const auto d = codec.decodeSensor({buf.data(), n}, WorkspaceBox{});
  ASSERT_TRUE(d.ok()) << core::toError(d.error).message;
  EXPECT_EQ(d.value.seqno, 5u);
  const std::array<std::uint8_t, 1> tiny{};
  EXPECT_EQ(codec.encodeSensor(s, std::span<std::uint8_t>()), 0u);
  (void)tiny;
}

TEST(EgmCodec, RejectsEachBadRobotMessageWithItsReason) {
  EgmCodec codec;
  auto encode = [](const abb::egm::EgmRobot& r) {
    std::string out;
    r.SerializeToString(&out);
    return out;
  };
  auto decode = [&](const std::string& bytes) {
    return codec.decodeRobot({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()})
        .error.reason;
  };
  abb::egm::EgmRobot good;
  good.mutable_header()->set_seqno(1);
  auto* j = good.mutable_feedback()->mutable_joints();
  for (int i = 0; i < 6; ++i) j->add_joints(10.0 * i);
  EXPECT_EQ(decode(encode(good)), EgmReject::kNone);

  EXPECT_EQ(decode(""), EgmReject::kEmpty);
  EXPECT_EQ(decode(std::string(2000, '\x01')), EgmReject::kTooLarge);
  EXPECT_EQ(decode("\xff\xff\xff\xff"), EgmReject::kParse);
  auto no_header = good;
  no_header.clear_header();
  EXPECT_EQ(decode(encode(no_header)), EgmReject::kMissingHeader);
  auto no_fb = good;
  no_fb.clear_feedback();
  EXPECT_EQ(decode(encode(no_fb)), EgmReject::kMissingPose);
  auto five = good;
  five.mutable_feedback()->mutable_joints()->mutable_joints()->RemoveLast();
  EXPECT_EQ(decode(encode(five)), EgmReject::kJointCount);
  auto nan = good;
  nan.mutable_feedback()->mutable_joints()->set_joints(2, std::nan(""));
  EXPECT_EQ(decode(encode(nan)), EgmReject::kNotFinite);
  auto far = good;
  far.mutable_feedback()->mutable_joints()->set_joints(5, 720.0);
  EXPECT_EQ(decode(encode(far)), EgmReject::kOutOfRange);
  auto bad_q = good;
  auto* pose = bad_q.mutable_feedback()->mutable_cartesian();
  pose->mutable_pos()->set_x(1);
  pose->mutable_pos()->set_y(2);
  pose->mutable_pos()->set_z(3);
  auto* o = pose->mutable_orient();
  o->set_u0(2);
  o->set_u1(0);
  o->set_u2(0);
  o->set_u3(0);
  EXPECT_EQ(decode(encode(bad_q)), EgmReject::kQuaternionNorm);
}

// Both codecs return core::Decoded: every rejection carries a sentence naming the field, and
// toError() turns it into "reject <reason>: <detail>".
TEST(EgmCodec, EveryRejectionNamesTheFieldItFound) {
  EgmCodec codec;
  auto decodeRobot = [&](const abb::egm::EgmRobot& r) {
    std::string bytes;
    r.SerializeToString(&bytes);
    return codec.decodeRobot({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  };
  abb::egm::EgmRobot good;
  good.mutable_header()->set_seqno(1);
  auto* j = good.mutable_feedback()->mutable_joints();
  for (int i = 0; i < 6; ++i) j->add_joints(10.0 * i);
  auto nan = good;
  nan.mutable_feedback()->mutable_joints()->set_joints(2, std::nan(""));
  const auto bad = decodeRobot(nan);
  ASSERT_FALSE(bad.ok());
  EXPECT_STREQ(bad.error.detail, "feedback joint is NaN or infinite");
  EXPECT_EQ(core::toError(bad.error).message,
            "reject NaN or infinite value: feedback joint is NaN or infinite");
  auto far = good;
  far.mutable_feedback()->mutable_joints()->set_joints(5, 720.0);
  EXPECT_NE(std::string(decodeRobot(far).error.detail).find("joint"), std::string::npos);
  auto far_pose = good;
  far_pose.mutable_feedback()->clear_joints();
  auto* c = far_pose.mutable_feedback()->mutable_cartesian();
  c->mutable_pos()->set_x(20000);
  c->mutable_pos()->set_y(0);
  c->mutable_pos()->set_z(0);
  c->mutable_orient()->set_u0(1);
  c->mutable_orient()->set_u1(0);
  c->mutable_orient()->set_u2(0);
  c->mutable_orient()->set_u3(0);
  const auto far_d = decodeRobot(far_pose);
  EXPECT_EQ(far_d.error.reason, EgmReject::kOutOfRange);
  EXPECT_NE(std::string(far_d.error.detail).find("position"), std::string::npos);

  // The sensor side: outside the box is out of range, and says which box.
  EgmSensorMessage s;
  s.seqno = 3;
  s.position_mm = {5000, 0, 0};
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  const std::size_t n = codec.encodeSensor(s, buf);
  ASSERT_GT(n, 0u);
  const auto outside = codec.decodeSensor({buf.data(), n}, WorkspaceBox{});
  EXPECT_EQ(outside.error.reason, EgmReject::kOutOfRange);
  EXPECT_NE(std::string(outside.error.detail).find("workspace"), std::string::npos);
  const auto empty = codec.decodeSensor({}, WorkspaceBox{});
  EXPECT_EQ(empty.error.reason, EgmReject::kEmpty);
  EXPECT_STRNE(empty.error.detail, "");
}

TEST(RapidCodec, RejectionsNameTheirFieldThroughTheSharedDecodedType) {
  const std::string line = "P,1,1.0,2.0,x,1.00000,0.00000,0.00000,0.00000,";
  std::string framed = line;
  char sum[8];
  std::snprintf(sum, sizeof sum, "%03u\n", rapidChecksum(line));
  framed += sum;
  const RapidDecoded<RapidCommand> d = decodeCommand({framed.data(), framed.size()});
  static_assert(std::is_same_v<decltype(d.error), core::DecodeError<RapidReject>>);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error.reason, RapidReject::kBadNumber);
  EXPECT_EQ(toError(d.error).message, "reject number: position field is not a number");
}

// ---------------------------------------------------------------- RAPID session + sim

VirtualControllerOptions rapidSimOptions() {
  VirtualControllerOptions o;
  o.rapid_port = 0;
  return o;
}

RapidClientOptions clientFor(int port) {
  RapidClientOptions c;
  c.port = port;
  // Not these tests' subject (the RapidFaults tests set their own): under ThreadSanitizer the
  // first reply of a fresh virtual controller can take over the default 300 ms, and the
  // reconnect that follows breaks a test that counts connections.
  c.reply_timeout_ms = 2000;
  return c;
}

// z10: a long move with a newer target waiting is left inside its zone for the next one
// (a corner path); fine always reaches each target. Both end at the last target.
TEST(RapidSession, FlyByZoneBlendsIntoTheNextMove) {
  for (const double zone_mm : {0.0, 10.0}) {
    SCOPED_TRACE(zone_mm);
    VirtualControllerOptions o = rapidSimOptions();
    o.movel.zone_mm = zone_mm;
    auto sim = VirtualController::start(o);
    ASSERT_TRUE(sim) << sim.error().message;
    auto client = RapidClient::start(clientFor((*sim)->rapidPort()), nullptr);
    ASSERT_TRUE(client) << client.error().message;
    const core::Pose first = offsetPose(0, 100, 0);  // 250 ms at 400 mm/s (+ 61 ms in fine)
    const core::Pose goal = offsetPose(0, 100, -40);
    ASSERT_TRUE((*client)->setTarget(first));
    ASSERT_TRUE(waitFor([&] { return (*sim)->state().state_code == kRapidStateMoving; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    ASSERT_TRUE((*client)->setTarget(goal));
    ASSERT_TRUE(waitFor([&] {
      return ((*sim)->state().tcp.position_mm - goal.position_mm).norm() < 0.2 &&
             (*sim)->state().state_code == kRapidStateHolding;
    })) << "sim TCP at "
        << (*sim)->state().tcp.position_mm.transpose();
    const auto s = (*sim)->state();
    if (zone_mm > 0) {
      EXPECT_EQ(s.moves_blended, 1u);
    } else {
      EXPECT_EQ(s.moves_blended, 0u);
      EXPECT_EQ(s.moves_completed, 2u);
    }
  }
}

TEST(RapidSession, StreamsToTheVirtualControllerWhichMoves) {
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  const auto dir = test::tempFile("rl2");
  std::filesystem::remove_all(dir);
  auto writer = core::TelemetryWriter::open(dir, {.format = core::TelemetryFormat::kCsv});
  ASSERT_TRUE(writer);
  auto stream = (*writer)->addStream<CommandRecord>("commands");
  ASSERT_TRUE(stream);
  {
    auto client = RapidClient::start(clientFor((*sim)->rapidPort()), *stream);
    ASSERT_TRUE(client) << client.error().message;
    const core::Pose goal = offsetPose(0, 40, -20);
    for (int i = 0; i < 50; ++i) {
      ASSERT_TRUE((*client)->setTarget(offsetPose(0, 40.0 * (i + 1) / 50, -20.0 * (i + 1) / 50)));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_TRUE(waitFor([&] {
      return ((*sim)->state().tcp.position_mm - goal.position_mm).norm() < 0.2 &&
             (*sim)->state().state_code == kRapidStateHolding;
    })) << "sim TCP at "
        << (*sim)->state().tcp.position_mm.transpose();
    const auto st = (*client)->stats();
    EXPECT_GE(st.acked, 1u);
    EXPECT_EQ(st.acked_with_pose, st.acked);
    EXPECT_EQ(st.rejected, 0u);
    EXPECT_EQ(st.connects, 1u);
    // The newest ack's pose: the arm on its straight way from the start to the goal, with the
    // orientation it kept, stamped between the first target and now.
    core::Pose measured;
    ASSERT_TRUE((*client)->takeFeedback(measured));
    EXPECT_FALSE((*client)->takeFeedback(measured)) << "the same ack handed out twice";
    const Eigen::Vector3d from = startPose().position_mm, along = goal.position_mm - from;
    const double t =
        std::clamp((measured.position_mm - from).dot(along) / along.squaredNorm(), 0.0, 1.0);
    EXPECT_LT((measured.position_mm - (from + t * along)).norm(), 1.0)
        << measured.position_mm.transpose();
    EXPECT_LT(core::angularDistanceRad(measured.orientation, goal.orientation), 1e-3);
    EXPECT_GT(measured.time_ns, goal.time_ns);
    EXPECT_LE(measured.time_ns, Clock::nowNs());
    const auto s = (*sim)->state();
    EXPECT_GE(s.move_min_ms, 61.0);
    EXPECT_LE(s.move_max_ms, 209.0);
    EXPECT_GT(s.moves_replaced + s.moves_completed, 0u);
    // Refused before the wire.
    core::Pose bad = goal;
    bad.position_mm.x() = std::nan("");
    EXPECT_FALSE((*client)->setTarget(bad));
    bad = goal;
    bad.position_mm.x() = 5000;
    EXPECT_FALSE((*client)->setTarget(bad));
  }
  (*writer)->flush();
  writer->reset();
  std::ifstream csv(dir / "commands.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header, "seq_index,send_ns,reply_ns,round_trip_ms,robot_state_code");
  int rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_GE(rows, 1);
  std::filesystem::remove_all(dir);
}

TEST(RapidSession, MalformedCorpusIsRejectedWithReasonsAndTheSessionContinues) {
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  auto sock = tcp::connect("127.0.0.1", (*sim)->rapidPort(), 1000);
  ASSERT_TRUE(sock) << sock.error().message;
  tcp::LineReader reader;
  int checked = 0;
  for (const auto& v : loadVectors()) {
    if (v.message.empty() || v.expect == "accept" || v.expect == "reject:truncated") continue;
    ASSERT_TRUE(tcp::sendAll(*sock, v.message));
    ASSERT_EQ(reader.next(*sock, 3000), tcp::LineReader::Event::kLine) << v.note;
    const auto reply = decodeReply(reader.line());
    ASSERT_TRUE(reply.ok()) << v.note;
    EXPECT_EQ(reply.value.kind, RapidReply::Kind::kReject) << v.note;
    EXPECT_EQ("reject:" + std::string(rejectReasonToken(reply.value.reason)), v.expect) << v.note;
    ++checked;
  }
  EXPECT_GE(checked, 15);
  // Still alive: a good command is acked, and an unreachable one rejected as such.
  RapidCommand good;
  good.seq = 9;
  good.position_mm = offsetPose(0, 10, 0).position_mm;
  good.orientation = startPose().orientation;
  RapidBuffer buf;
  ASSERT_TRUE(tcp::sendAll(*sock, std::string_view(buf.data(), encodeCommand(good, buf))));
  ASSERT_EQ(reader.next(*sock, 3000), tcp::LineReader::Event::kLine);
  auto reply = decodeReply(reader.line());
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply.value.kind, RapidReply::Kind::kAck);
  EXPECT_EQ(reply.value.seq, 9u);
  RapidCommand far = good;
  far.seq = 10;
  far.position_mm = {800, 800, 1100};  // inside the box, beyond the 810 mm reach
  ASSERT_TRUE(tcp::sendAll(*sock, std::string_view(buf.data(), encodeCommand(far, buf))));
  ASSERT_EQ(reader.next(*sock, 3000), tcp::LineReader::Event::kLine);
  reply = decodeReply(reader.line());
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply.value.reason, RapidReject::kUnreachable);
  EXPECT_GE((*sim)->state().commands_rejected, 16u);
}

TEST(RapidFaults, ControllerRestartedMidStreamIsReconnectedWithinOneSecond) {
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  const int port = (*sim)->rapidPort();
  auto client = RapidClient::start(clientFor(port), nullptr);
  ASSERT_TRUE(client);
  std::atomic<bool> streaming{true};
  std::thread producer([&] {
    for (int i = 0; streaming; ++i) {
      (void)(*client)->setTarget(offsetPose(0, 20.0 * std::sin(i * 0.01), 0));
      std::this_thread::sleep_for(std::chrono::milliseconds(4));
    }
  });
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked >= 5; }));
  sim->reset();  // the controller dies mid-stream
  ASSERT_TRUE(waitFor([&] { return !(*client)->stats().connected; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // down for a while
  auto opts = rapidSimOptions();
  opts.rapid_port = port;
  auto restarted = VirtualController::start(opts);
  ASSERT_TRUE(restarted) << restarted.error().message;
  const auto t0 = Clock::nowNs();
  const auto acked_before = (*client)->stats().acked;
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked > acked_before; }));
  const double reconnect_ms = core::nsToMs(Clock::nowNs() - t0);
  streaming = false;
  producer.join();
  EXPECT_LT(reconnect_ms, 1000.0) << "backoff_max_ms bounds the reconnect delay";
  EXPECT_EQ((*client)->stats().connects, 2u);  // no connection to a dying controller
  EXPECT_GE((*restarted)->state().commands_accepted, 1u);
  std::printf("reconnected and acked %.0f ms after the controller came back\n", reconnect_ms);
}

// `periscope sim-robot` as a separate process, killed with SIGKILL mid-stream and restarted.
pid_t spawnSimRobot(int port) {
  const std::string set = "robot.rapid_port=" + std::to_string(port);
  std::vector<std::string> args{PERISCOPE_EXE, "--log-level", "warn", "--set", set, "sim-robot"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, PERISCOPE_EXE, nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

TEST(RapidFaults, SimRobotProcessKilledAndRestartedIsReconnected) {
  int port = 0;
  {
    auto probe = tcp::listen("127.0.0.1", 0);  // a free port, released before the child binds
    ASSERT_TRUE(probe);
    port = tcp::localPort(*probe);
  }
  pid_t child = spawnSimRobot(port);
  ASSERT_GT(child, 0);
  auto client = RapidClient::start(clientFor(port), nullptr);
  ASSERT_TRUE(client);
  std::atomic<bool> streaming{true};
  std::thread producer([&] {
    for (int i = 0; streaming; ++i) {
      (void)(*client)->setTarget(offsetPose(0, 20.0 * std::sin(i * 0.01), 0));
      std::this_thread::sleep_for(std::chrono::milliseconds(4));
    }
  });
  const bool first = waitFor([&] { return (*client)->stats().acked >= 5; }, 10000);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  bool dropped = first && waitFor([&] { return !(*client)->stats().connected; });
  child = dropped ? spawnSimRobot(port) : -1;
  const auto t0 = Clock::nowNs();
  const auto acked = (*client)->stats().acked;
  const bool resumed =
      child > 0 && waitFor([&] { return (*client)->stats().acked > acked; }, 10000);
  const double resume_ms = core::nsToMs(Clock::nowNs() - t0);
  streaming = false;
  producer.join();
  if (child > 0) {
    ::kill(child, SIGTERM);
    ::waitpid(child, nullptr, 0);
  }
  ASSERT_TRUE(first) << "no acks from periscope sim-robot on port " << port;
  ASSERT_TRUE(dropped);
  ASSERT_TRUE(resumed);
  // Includes the new process's start-up; the reconnect itself is bounded by backoff_max_ms.
  std::printf("resumed %.0f ms after restarting periscope sim-robot\n", resume_ms);
  // A SIGKILLed process's sockets close in no particular order: a connect may land in the
  // dying listener's backlog first.
  EXPECT_GE((*client)->stats().connects, 2u);
}

// The send-rate limit paces targets, never a stop: a hold right after a target goes out at
// once, not one period later.
TEST(RapidSession, HoldRightAfterATargetIsNotRateLimited) {
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  auto opts = clientFor((*sim)->rapidPort());
  opts.min_send_period_ms = 1000;
  auto client = RapidClient::start(opts, nullptr);
  ASSERT_TRUE(client) << client.error().message;
  ASSERT_TRUE((*client)->setTarget(offsetPose(0, 20, 0)));
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked >= 1; }));
  const auto t0 = std::chrono::steady_clock::now();
  (*client)->requestHold();
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().holds_sent >= 1; }));
  const double hold_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // Generous for a loaded machine, yet far below the 1000 ms period a paced hold would wait.
  EXPECT_LT(hold_ms, 500.0);
  ASSERT_TRUE(waitFor([&] { return (*sim)->state().state_code == kRapidStateHolding; }));
}

// Feedback comes only in acks: a held arm must still report its pose, so the client repeats
// the hold every hold_refresh_ms and each ack's pose is taken. (With hold_refresh_ms = 0, as
// before the refresh, one hold goes out and the feedback stops.)
TEST(RapidSession, AHeldArmKeepsReportingItsPose) {
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  auto opts = clientFor((*sim)->rapidPort());
  opts.hold_refresh_ms = 50;
  auto client = RapidClient::start(opts, nullptr);
  ASSERT_TRUE(client) << client.error().message;
  (*client)->requestHold();
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked_with_pose >= 1; }));
  core::Pose pose;
  while ((*client)->takeFeedback(pose)) {
  }
  // Five more holds and five more poses, without any new request from the caller.
  const auto holds = (*client)->stats().holds_sent;
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().holds_sent >= holds + 5; }))
      << (*client)->stats().holds_sent;
  EXPECT_TRUE((*client)->takeFeedback(pose)) << "no new pose while held";
  EXPECT_EQ((*sim)->state().state_code, kRapidStateHolding);
  EXPECT_EQ((*client)->stats().sent, (*client)->stats().holds_sent) << "only holds went out";
}

// A controller on loopback that answers each command with what `answer` makes of it (a whole
// line, checksum and '\n' included), on whichever connection the client opens. Its thread
// serves until the fake is destroyed.
class ScriptedRapidController {
 public:
  using Answer = std::function<std::string(const RapidCommand&)>;
  explicit ScriptedRapidController(Answer answer) : answer_(std::move(answer)) {
    auto l = tcp::listen("127.0.0.1", 0);
    if (l) listener_ = std::move(*l);
    thread_ = std::thread([this] { serve(); });
  }
  ~ScriptedRapidController() {
    stop_.store(true);
    thread_.join();
  }
  int port() const { return listener_.valid() ? tcp::localPort(listener_) : -1; }
  int connections() const { return connections_.load(); }

 private:
  void serve() {
    tcp::Socket peer;
    tcp::LineReader reader;
    while (!stop_.load()) {
      if (!peer.valid()) {
        auto c = tcp::accept(listener_, 20);
        if (c && c->valid()) {
          peer = std::move(*c);
          reader.reset();
          connections_.fetch_add(1);
        }
        continue;
      }
      const auto ev = reader.next(peer, 20);
      if (ev == tcp::LineReader::Event::kTimeout) continue;
      if (ev != tcp::LineReader::Event::kLine) {
        peer.close();  // the client dropped the link: wait for its next connection
        continue;
      }
      const auto cmd = decodeCommand(reader.line());
      if (cmd.ok()) (void)tcp::sendAll(peer, answer_(cmd.value));
    }
  }
  Answer answer_;
  tcp::Socket listener_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::thread thread_;
};

std::string poseAck(std::uint32_t seq, const std::string& pose_fields) {
  return framed("A," + std::to_string(seq) + ",1," + pose_fields);
}

// An ack with a damaged line (its checksum off) is a protocol error like a missing one: the
// client drops the link when the reply is overdue and reconnects; meanwhile the controller
// holds on its own watchdog.
TEST(RapidFaults, DamagedAckIsNeverTakenAndTheLinkIsDropped) {
  ScriptedRapidController fake([](const RapidCommand& c) {
    std::string line = poseAck(c.seq, "515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,");
    line[line.size() - 2] = line[line.size() - 2] == '9' ? '0' : '9';
    return line;
  });
  ASSERT_GT(fake.port(), 0);
  auto opts = clientFor(fake.port());
  opts.reply_timeout_ms = 100;
  auto client = RapidClient::start(opts, nullptr);
  ASSERT_TRUE(client);
  ASSERT_TRUE((*client)->setTarget(offsetPose(0, 5, 0)));
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().reply_timeouts >= 1; }));
  ASSERT_TRUE(waitFor([&] { return fake.connections() >= 2; })) << "the client never reconnected";
  core::Pose pose;
  EXPECT_FALSE((*client)->takeFeedback(pose));
  EXPECT_EQ((*client)->stats().acked, 0u);
}

// The RAPID link's configuration for a scripted controller on loopback.
RobotConfig rapidLinkTo(int port) {
  RobotConfig config;
  config.mode = RobotMode::kRapid;
  config.address = "127.0.0.1";
  config.rapid_port = port;
  return config;
}

// An ack whose framing is sound but whose pose is unusable (NaN, or a place the IRB140 cannot
// be) answers its command: the link stays up, nothing times out, and the pose is left out,
// counted, with its reason on the status line, as EGM treats its advisory poses.
TEST(RapidFaults, AckWithAnUnusablePoseIsTakenWithoutThePose) {
  std::atomic<int> which{0};
  ScriptedRapidController fake([&](const RapidCommand& c) {
    switch (which.load()) {
      case 0:
        return poseAck(c.seq, "nan,0.0,500.0,1.00000,0.00000,0.00000,0.00000,");
      case 1:
        return poseAck(c.seq, "2000.0,0.0,500.0,1.00000,0.00000,0.00000,0.00000,");
      default:
        return poseAck(c.seq, "515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,");
    }
  });
  ASSERT_GT(fake.port(), 0);
  auto link = openRobotLink(rapidLinkTo(fake.port()), nullptr);
  ASSERT_TRUE(link) << link.error().message;
  core::Pose pose;
  std::array<double, 6> joints{};
  ASSERT_TRUE((*link)->sendTarget(offsetPose(0, 1, 0)));
  ASSERT_TRUE(waitFor([&] {
    return (*link)->statusLine().find("(ack poses dropped 1, last: notfinite:") !=
           std::string::npos;
  })) << (*link)->statusLine();
  EXPECT_EQ((*link)->statusLine().find("acks without pose"), std::string::npos)
      << "a dropped pose is no older module: " << (*link)->statusLine();
  which.store(1);
  ASSERT_TRUE((*link)->sendTarget(offsetPose(0, 2, 0)));
  ASSERT_TRUE(waitFor([&] {
    return (*link)->statusLine().find(
               "(ack poses dropped 2, last: range: measured pose beyond "
               "the IRB140's reach)") != std::string::npos;
  })) << (*link)->statusLine();
  EXPECT_FALSE((*link)->pollFeedback(pose, joints));
  which.store(2);
  ASSERT_TRUE((*link)->sendTarget(offsetPose(0, 3, 0)));
  ASSERT_TRUE(waitFor([&] { return (*link)->pollFeedback(pose, joints); }))
      << (*link)->statusLine();
  EXPECT_LT((pose.position_mm - Eigen::Vector3d(515.0, -12.5, 712.0)).norm(), 1e-9);
  const std::string status = (*link)->statusLine();
  EXPECT_NE(status.find("connected sent 3 acked 3 rejected 0 resent 0 timeouts 0 reconnects 0"),
            std::string::npos)
      << status;
  EXPECT_EQ(fake.connections(), 1);
}

// A controller running the older TCPconnection.mod acks without a pose: the link works as
// before, reports no feedback once it has seen such acks, and says why in its status line. The
// current module's ack gives the pose, stamped on arrival, without joints.
TEST(RapidFaults, OldModuleAcksWithoutAPoseAndTheCurrentOneWithIt) {
  std::atomic<bool> with_pose{false};
  ScriptedRapidController fake([&](const RapidCommand& c) {
    if (!with_pose.load()) return framed("A," + std::to_string(c.seq) + ",1,");
    return poseAck(c.seq, "515.0,-12.5,712.0,0.50000,-0.50000,0.50000,-0.50000,");
  });
  ASSERT_GT(fake.port(), 0);
  auto link = openRobotLink(rapidLinkTo(fake.port()), nullptr);
  ASSERT_TRUE(link) << link.error().message;
  EXPECT_TRUE((*link)->hasFeedback()) << "before any ack the link expects the pose";
  core::Pose pose;
  std::array<double, 6> joints{};
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE((*link)->sendTarget(offsetPose(0, i, 0)));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(waitFor([&] { return !(*link)->hasFeedback(); })) << (*link)->statusLine();
  EXPECT_FALSE((*link)->pollFeedback(pose, joints));
  EXPECT_NE((*link)->statusLine().find("acks without pose"), std::string::npos)
      << (*link)->statusLine();

  with_pose.store(true);
  const core::TimestampNs sent_ns = Clock::nowNs();
  ASSERT_TRUE((*link)->sendTarget(offsetPose(0, 9, 0)));
  ASSERT_TRUE(waitFor([&] { return (*link)->pollFeedback(pose, joints); }));
  EXPECT_TRUE((*link)->hasFeedback());
  EXPECT_LT((pose.position_mm - Eigen::Vector3d(515.0, -12.5, 712.0)).norm(), 1e-9);
  EXPECT_LT(core::angularDistanceRad(pose.orientation, Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5)),
            1e-9);
  EXPECT_GT(pose.time_ns, sent_ns);
  EXPECT_LE(pose.time_ns, Clock::nowNs());
  for (double j : joints) EXPECT_TRUE(std::isnan(j)) << "the ack carries no joints";
}

TEST(RapidFaults, NoReplyDropsTheLinkAndTheControllerHolds) {
  // A controller that accepts and reads but never answers.
  auto listener = tcp::listen("127.0.0.1", 0);
  ASSERT_TRUE(listener);
  auto opts = clientFor(tcp::localPort(*listener));
  opts.reply_timeout_ms = 100;
  auto client = RapidClient::start(opts, nullptr);
  ASSERT_TRUE(client);
  auto mute = tcp::accept(*listener, 3000);
  ASSERT_TRUE(mute && mute->valid());
  ASSERT_TRUE((*client)->setTarget(offsetPose(0, 5, 0)));
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().reply_timeouts >= 1; }));
  EXPECT_EQ((*client)->stats().acked, 0u);

  // The controller side: when commands stop, its watchdog stops the motion.
  auto sim_opts = rapidSimOptions();
  sim_opts.stale_command_ms = 150;
  sim_opts.movel.min_ms = sim_opts.movel.max_ms = sim_opts.movel.fixed_ms = 2000;  // slow move
  auto sim = VirtualController::start(sim_opts);
  ASSERT_TRUE(sim);
  // A client that sends one command and then falls silent without closing (a hung PC).
  auto silent = tcp::connect("127.0.0.1", (*sim)->rapidPort(), 1000);
  ASSERT_TRUE(silent);
  RapidCommand cmd;
  cmd.seq = 1;
  cmd.position_mm = offsetPose(0, 50, 0).position_mm;
  cmd.orientation = startPose().orientation;
  RapidBuffer buf;
  ASSERT_TRUE(tcp::sendAll(*silent, std::string_view(buf.data(), encodeCommand(cmd, buf))));
  ASSERT_TRUE(waitFor([&] { return (*sim)->state().state_code == kRapidStateMoving; }));
  ASSERT_TRUE(waitFor([&] { return (*sim)->state().watchdog_stops >= 1; }));
  const auto held = (*sim)->state();
  EXPECT_EQ(held.state_code, kRapidStateHolding);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(((*sim)->state().tcp.position_mm - held.tcp.position_mm).norm(), 0.0);
}

// The client thread, idle on its eventfd with the arm held and no new target to send, still
// watches the socket: a controller that vanishes then (the virtual controller stopped, or a bare
// peer closing its end) is reported as a dropped link well within the reply timeout, with
// nothing sent to it meanwhile, rather than found out only when the next target goes unanswered.
TEST(RapidFaults, ControllerVanishingWhileTheClientWaitsForATargetIsSeenWithinTheReplyTimeout) {
  constexpr int kReplyTimeoutMs = 500;
  // From `since_ns` (just before the controller went) to the client's stats showing no link.
  const auto msToLinkDown = [](RapidClient& client, core::TimestampNs since_ns) {
    const bool down = waitFor([&] { return !client.stats().connected; }, 5000);
    return down ? core::nsToMs(Clock::nowNs() - since_ns) : -1.0;
  };

  // The virtual controller, holding the arm after a move, is stopped.
  auto sim = VirtualController::start(rapidSimOptions());
  ASSERT_TRUE(sim) << sim.error().message;
  auto opts = clientFor((*sim)->rapidPort());
  opts.reply_timeout_ms = kReplyTimeoutMs;
  opts.hold_refresh_ms = 0;  // truly idle: no repeated hold goes out while the arm holds
  auto client = RapidClient::start(opts, nullptr);
  ASSERT_TRUE(client) << client.error().message;
  ASSERT_TRUE((*client)->setTarget(offsetPose(0, 10, 0)));
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked >= 1; }));
  (*client)->requestHold();
  ASSERT_TRUE(waitFor([&] { return (*client)->stats().acked >= 2; }));
  ASSERT_TRUE(waitFor([&] { return (*sim)->state().state_code == kRapidStateHolding; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // idle on the eventfd
  const auto before = (*client)->stats();
  ASSERT_TRUE(before.connected);
  const auto stop_ns = Clock::nowNs();
  sim->reset();
  const double stopped_ms = msToLinkDown(**client, stop_ns);
  const auto after = (*client)->stats();
  EXPECT_GE(stopped_ms, 0.0) << "the link still reads as up after the controller stopped";
  EXPECT_LT(stopped_ms, kReplyTimeoutMs);
  EXPECT_EQ(after.sent, before.sent) << "nothing is sent while no target is new";
  EXPECT_EQ(after.reply_timeouts, 0u) << "seen as a closed socket, not as a missing reply";
  EXPECT_FALSE(after.last_error.empty());

  // A bare peer that accepted the client, never saw a target, and closes its end.
  auto listener = tcp::listen("127.0.0.1", 0);
  ASSERT_TRUE(listener) << listener.error().message;
  auto bare_opts = clientFor(tcp::localPort(*listener));
  bare_opts.reply_timeout_ms = kReplyTimeoutMs;
  auto bare_client = RapidClient::start(bare_opts, nullptr);
  ASSERT_TRUE(bare_client) << bare_client.error().message;
  auto peer = tcp::accept(*listener, 3000);
  ASSERT_TRUE(peer && peer->valid());
  ASSERT_TRUE(waitFor([&] { return (*bare_client)->stats().connected; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  listener->close();  // no reconnect to come back to
  const auto close_ns = Clock::nowNs();
  peer->close();
  const double closed_ms = msToLinkDown(**bare_client, close_ns);
  EXPECT_GE(closed_ms, 0.0) << "the link still reads as up after the peer closed";
  EXPECT_LT(closed_ms, kReplyTimeoutMs);
  EXPECT_EQ((*bare_client)->stats().sent, 0u);
  EXPECT_EQ((*bare_client)->stats().reply_timeouts, 0u);
  std::printf(
      "link reported down %.1f ms after the controller stopped, %.1f ms after the peer "
      "closed (reply timeout %d ms)\n",
      stopped_ms, closed_ms, kReplyTimeoutMs);
}

// ---------------------------------------------------------------- EGM session + sim

TEST(EgmSession, VirtualRobotFollowsTheSensorTarget) {
  EgmServerOptions so;
  so.port = 0;
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  VirtualControllerOptions vo;
  vo.protocol = VirtualControllerOptions::Protocol::kEgm;
  vo.egm_sensor_port = (*server)->port();
  auto sim = VirtualController::start(vo);
  ASSERT_TRUE(sim) << sim.error().message;

  // No target yet: the server echoes the feedback and the robot stays put.
  EgmFeedback fb;
  ASSERT_TRUE(waitFor([&] { return (*server)->takeFeedback(fb) && fb.has_pose; }));
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().echoed >= 10; }));
  EXPECT_LT(((*sim)->state().tcp.position_mm - startPose().position_mm).norm(), 1e-6);

  const core::Pose goal = offsetPose(-30, 25, 10);
  ASSERT_TRUE(waitFor([&] {
    core::Pose g = goal;
    g.time_ns = Clock::nowNs();  // keep it fresh
    (void)(*server)->setTarget(g);
    return ((*sim)->state().tcp.position_mm - goal.position_mm).norm() < 0.5;
  })) << (*sim)->state().tcp.position_mm.transpose();
  ASSERT_TRUE(waitFor([&] { return (*server)->takeFeedback(fb); }));
  EXPECT_TRUE(fb.has_joints);
  EXPECT_LT((fb.pose.position_mm - goal.position_mm).norm(), 5.0);
  const auto st = (*server)->stats();
  EXPECT_EQ(st.rejected, 0u);
  EXPECT_EQ(st.sessions, 1u);
  EXPECT_GE(st.replied, 10u);
  core::Pose bad = goal;
  bad.orientation.coeffs() *= 2.0;
  EXPECT_FALSE((*server)->setTarget(bad));

  // Targets stop: after target_timeout_ms the server echoes and the robot holds still.
  const auto echoed = (*server)->stats().echoed;
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().echoed > echoed + 20; }));
  const auto p1 = (*sim)->state().tcp.position_mm;
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  EXPECT_LT(((*sim)->state().tcp.position_mm - p1).norm(), 0.5);
}

TEST(EgmFaults, LostAndReorderedRobotMessagesAreHandledBySeqno) {
  EgmServerOptions so;
  so.port = 0;
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  auto robot = udp::Socket::bind("127.0.0.1", 0);
  ASSERT_TRUE(robot);
  auto to = net::SocketAddress::numeric("127.0.0.1", (*server)->port());
  ASSERT_TRUE(to);
  EgmCodec codec;
  std::array<std::uint8_t, kEgmMaxMessageBytes> buf{};
  std::uint64_t replies = 0;
  auto sendSeq = [&](std::uint32_t seqno) {
    EgmRobotMessage m;
    m.seqno = seqno;
    m.has_pose = true;
    m.feedback_position_mm = startPose().position_mm;
    m.feedback_orientation = startPose().orientation;
    // One at a time, so that draining never merges two of them.
    const auto received = (*server)->stats().received;
    ASSERT_TRUE(robot->send({buf.data(), codec.encodeRobot(m, buf)}, *to));
    ASSERT_TRUE(waitFor([&] { return (*server)->stats().received > received; }));
    net::SocketAddress from;
    if (robot->waitReadable(50))
      while (robot->receive(buf, from) >= 0) ++replies;
  };
  for (std::uint32_t s : {1u, 2u, 3u, 6u, 5u, 6u, 7u}) sendSeq(s);
  auto st = (*server)->stats();
  EXPECT_EQ(st.missed, 2u);     // 4 and 5 looked lost when 6 came...
  EXPECT_EQ(st.reordered, 2u);  // ...then 5 arrived late and 6 twice: both dropped
  EXPECT_EQ(st.sessions, 1u);
  sendSeq(1);  // the robot restarted EGM
  st = (*server)->stats();
  EXPECT_EQ(st.sessions, 1u) << "1 is within the reorder window after 7: stale, not a session";
  sendSeq(100000);  // far ahead: a new session
  sendSeq(3);       // far behind 100000: a new session
  st = (*server)->stats();
  EXPECT_EQ(st.sessions, 3u);
  // Every message in order is answered; the last answer may still be on its way out.
  ASSERT_TRUE(waitFor([&] {
    st = (*server)->stats();
    return st.replied == st.received - st.reordered;
  })) << "replied "
      << st.replied << " received " << st.received << " reordered " << st.reordered;
  ASSERT_TRUE(waitFor([&] {
    net::SocketAddress from;
    while (robot->receive(buf, from) >= 0) ++replies;
    return replies == st.replied;
  }));
  // A malformed datagram is rejected and the server keeps answering.
  const std::array<std::uint8_t, 3> junk{0xff, 0xff, 0xff};
  ASSERT_TRUE(robot->send(junk, *to));
  ASSERT_TRUE(waitFor([&] { return (*server)->stats().rejected == 1; }));
  EXPECT_EQ((*server)->stats().last_reject, EgmReject::kParse);
  EXPECT_NE(std::string((*server)->stats().last_reject_detail).find("EgmRobot"), std::string::npos)
      << (*server)->stats().last_reject_detail;
  sendSeq(4);
  EXPECT_TRUE(waitFor([&] { return (*server)->stats().replied == st.replied + 1; }))
      << "replied " << (*server)->stats().replied << ", was " << st.replied;
}

// Two kinds of bad datagram alternate while another thread reads stats(): every reason it
// sees comes with that reason's own detail, never the other one's.
TEST(EgmFaults, LastRejectReasonAndDetailAreNeverTorn) {
  EgmServerOptions so;
  so.port = 0;
  auto server = EgmSensorServer::start(so, nullptr);
  ASSERT_TRUE(server) << server.error().message;
  auto robot = udp::Socket::bind("127.0.0.1", 0);
  ASSERT_TRUE(robot);
  auto to = net::SocketAddress::numeric("127.0.0.1", (*server)->port());
  ASSERT_TRUE(to);
  std::atomic<bool> done{false};
  std::atomic<int> torn{0}, seen{0};
  std::string torn_example;
  std::thread reader([&] {
    while (!done.load()) {
      const auto st = (*server)->stats();
      if (st.last_reject == EgmReject::kNone) continue;
      seen.fetch_add(1);
      const std::string detail = st.last_reject_detail;
      const bool matches = st.last_reject == EgmReject::kEmpty
                               ? detail == "empty datagram"
                               : detail.find("EgmRobot") != std::string::npos;
      if (!matches && torn.fetch_add(1) == 0)
        torn_example = std::string(egmRejectText(st.last_reject)) + " with '" + detail + "'";
    }
  });
  const std::array<std::uint8_t, 3> junk{0xff, 0xff, 0xff};
  constexpr int kPairs = 20000;
  for (int i = 0; i < kPairs; ++i) {
    robot->send({}, *to);    // empty: kEmpty
    robot->send(junk, *to);  // not a protobuf: kParse
    if (i % 64 == 0) waitFor([&] { return (*server)->stats().received >= 2u * i; }, 1000);
  }
  waitFor([&] { return (*server)->stats().received >= 2u * kPairs; }, 10000);
  done.store(true);
  reader.join();
  EXPECT_GT((*server)->stats().rejected, 0u);
  EXPECT_GT(seen.load(), 0);
  EXPECT_EQ(torn.load(), 0) << "first torn pair: " << torn_example;
}

}  // namespace
}  // namespace periscope::robotlink
