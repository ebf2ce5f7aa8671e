// robotlink/rapid_message.h — the RAPID-socket text protocol: a pure codec (docs/protocol.md).
//
// One command or reply is one line of at most 80 characters (RAPID's string limit), fields
// separated by ',', terminated by '\n', ending in a checksum RAPID can compute: the sum of the
// character codes of everything before the checksum field, modulo 256, as three digits.
//
// clang-format off
//   command  P,<seq>,<x_mm>,<y_mm>,<z_mm>,<qw>,<qx>,<qy>,<qz>,<sum>\n   mm 1 decimal, q 5 decimals
//   hold     H,<seq>,<sum>\n                                            stop where you are
//   ack      A,<seq>,<state>,<x_mm>,<y_mm>,<z_mm>,<qw>,<qx>,<qy>,<qz>,<sum>\n
//            state: 0 holding, 1 moving, >= 100 controller error; the controller's measured
//            tool0 pose (base frame, wobj0) read when it acked, same formats as the command
//   old ack  A,<seq>,<state>,<sum>\n      a controller running the older module: no pose
//   reject   R,<seq>,<reason>,<sum>\n     reason: a token from rejectReasonToken()
//            busy / client: sent once, seq 0, right after accept; the controller then closes
// clang-format on
//
// Every function here is pure: no I/O, no allocation, thread-safe. Decoders check size,
// separators, numbers, checksum, finiteness, ranges and the quaternion norm, and say why they
// reject (core/decoded.h). An ack's pose only feeds reprojection while its seq and state are
// what safety needs, so a well-framed ack whose pose is non-finite, out of range or not unit is
// accepted without the pose, the reason in RapidReply::pose_error. The workspace box depends on
// configuration, so decodeCommand does not check it: whoever holds the box calls insideWorkspace()
// (the client before it sends, the virtual controller on receipt, answering kOutOfWorkspace).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "core/decoded.h"

namespace periscope::robotlink {

constexpr std::size_t kRapidMaxMessageChars = 80;     // including the '\n'
constexpr std::uint32_t kRapidSeqModulo = 1'000'000;  // seq in [0, 999999]: exact in a RAPID num
constexpr double kRapidMaxAbsPosition_mm = 9999.9;    // what fits the wire format
constexpr double kRapidQuaternionNormTolerance = 1e-3;
// The longest ack with a pose (six-digit seq, every field negative) is 74 characters plus the
// state's digits: a state of up to five digits keeps it within 80.
constexpr int kRapidMaxPoseAckState = 99'999;

enum class RapidReject : std::uint8_t {
  kNone = 0,
  kEmpty,           // no bytes
  kTooLong,         // more than 80 characters
  kTruncated,       // no '\n' terminator
  kBadType,         // first character is not a known message type
  kFieldCount,      // missing or extra separators
  kBadNumber,       // a field is not a number
  kBadChecksum,     // checksum field does not match the characters
  kNotFinite,       // NaN or infinity
  kOutOfRange,      // seq or position outside what the wire format allows
  kQuaternionNorm,  // |q| differs from 1 by more than kRapidQuaternionNormTolerance
  kOutOfWorkspace,  // position outside the configured box (insideWorkspace)
  kUnreachable,     // no joint solution (controller side: CalcJointT failed)
  // Session rules (docs/protocol.md "Sessions"): not about the bytes or the target.
  kDuplicate,   // seq not newer than the last one applied in this session: not applied again
  kBusy,        // another session controls the arm: this connection is closed after the line
  kNotAllowed,  // the client's address is not the configured one: closed after the line
  kLast = kNotAllowed,
};
std::string_view rejectReasonToken(RapidReject r);          // "checksum", "workspace", ...
RapidReject rejectReasonFromToken(std::string_view token);  // kNone if unknown
// The name core::toError() gives a rejection: its wire token.
inline std::string_view reasonName(RapidReject r) {
  return rejectReasonToken(r);
}
// True for the reasons that say the bytes were damaged (framing, fields, numbers, checksum),
// as opposed to a well-formed target the controller refused (range, workspace, reachability).
bool rapidRejectMeansDamaged(RapidReject r);
// True for kBusy and kNotAllowed: the controller refused the connection itself and closes it.
bool rapidRejectEndsSession(RapidReject r);
// Within one session seq must increase: true if `seq` comes after `last` modulo kRapidSeqModulo
// (ahead by less than half the modulus, so a wrap from 999999 to 0 is newer).
bool rapidSeqIsNewer(std::uint32_t seq, std::uint32_t last);

struct RapidCommand {
  enum class Kind : std::uint8_t { kPose, kHold } kind = Kind::kPose;
  std::uint32_t seq = 0;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // normalised by decode
};

constexpr int kRapidStateHolding = 0;
constexpr int kRapidStateMoving = 1;
constexpr int kRapidStateErrorBase = 100;  // controller error codes start here

struct RapidReply {
  enum class Kind : std::uint8_t { kAck, kReject } kind = Kind::kAck;
  std::uint32_t seq = 0;
  int state_code = kRapidStateHolding;      // ack only
  RapidReject reason = RapidReject::kNone;  // reject only
  // Ack only: the measured tool0 pose the controller read when it acked; false for the old
  // 3-field ack. Encoded only when true (and then asserted finite and within the wire range).
  bool has_pose = false;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // normalised by decode
  // Ack only, set by decode: why the pose fields the ack carried were dropped (has_pose false),
  // kNone if there were none or they were usable. Never encoded.
  core::DecodeError<RapidReject> pose_error{};
};

// Why a decoder rejected: the reason and a sentence naming the field.
using RapidDecodeError = core::DecodeError<RapidReject>;
template <class T>
using RapidDecoded = core::Decoded<T, RapidReject>;

using RapidBuffer = std::array<char, kRapidMaxMessageChars>;

// 8-bit sum of character codes, as RAPID's StrToByte(..\Char) loop computes it.
std::uint8_t rapidChecksum(std::string_view chars);

// Writes the message into `out`; returns its length (<= 80, ending in '\n'). Positions are
// rounded to 0.1 mm and quaternion components to 1e-5; seq is taken modulo kRapidSeqModulo.
// Asserts that the values are finite and within kRapidMaxAbsPosition_mm (callers validate).
std::size_t encodeCommand(const RapidCommand& cmd, RapidBuffer& out);
std::size_t encodeReply(const RapidReply& reply, RapidBuffer& out);

RapidDecoded<RapidCommand> decodeCommand(std::span<const char> bytes);
// The seq field of a line the decoder rejected, if it still reads as one (second field, an
// unsigned integer below kRapidSeqModulo): a reject names it so the sender can resend.
std::optional<std::uint32_t> rapidPeekSeq(std::span<const char> bytes);
RapidDecoded<RapidReply> decodeReply(std::span<const char> bytes);

// Box workspace in the robot base frame, mm.
struct WorkspaceBox {
  Eigen::Vector3d min_mm{-810.0, -810.0, -200.0};
  Eigen::Vector3d max_mm{810.0, 810.0, 1200.0};
};
bool insideWorkspace(const Eigen::Vector3d& p_mm, const WorkspaceBox& ws);

}  // namespace periscope::robotlink
