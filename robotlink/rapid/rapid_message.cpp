// robotlink/rapid/rapid_message.cpp — encode/decode of the RAPID-socket text lines.
#include "robotlink/rapid_message.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace periscope::robotlink {
namespace {

constexpr std::size_t kMaxFields = 10;

struct Fields {
  std::array<std::string_view, kMaxFields> f{};
  std::size_t count = 0;
  bool overflow = false;
};

// Splits `body` (without the '\n') at ','. Empty fields are kept (and fail number parsing).
Fields split(std::string_view body) {
  Fields out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = body.find(',', start);
    const std::string_view field = body.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (out.count == kMaxFields) {
      out.overflow = true;
      return out;
    }
    out.f[out.count++] = field;
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

bool parseDouble(std::string_view s, double& v) {
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool parseUnsigned(std::string_view s, std::uint32_t& v) {
  if (s.empty() || s.size() > 9) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool parseInt(std::string_view s, int& v) {
  if (s.empty() || s.size() > 9) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

// Common framing: length, terminator, checksum. On success `body` is the line without
// '\n' and without the checksum field, `fields` its fields.
RapidDecodeError frame(std::span<const char> bytes, Fields& fields) {
  if (bytes.empty()) return {RapidReject::kEmpty, "no bytes"};
  if (bytes.size() > kRapidMaxMessageChars)
    return {RapidReject::kTooLong, "message longer than 80 characters"};
  const std::string_view all(bytes.data(), bytes.size());
  if (all.back() != '\n') return {RapidReject::kTruncated, "no '\\n' terminator"};
  const std::string_view line = all.substr(0, all.size() - 1);
  if (line.find('\n') != std::string_view::npos)
    return {RapidReject::kFieldCount, "more than one line"};
  const std::size_t last_comma = line.rfind(',');
  if (last_comma == std::string_view::npos) return {RapidReject::kFieldCount, "no ',' separator"};
  const std::string_view sum_field = line.substr(last_comma + 1);
  std::uint32_t sum = 0;
  if (sum_field.size() != 3 || !parseUnsigned(sum_field, sum))
    return {RapidReject::kBadNumber, "checksum field is not three digits"};
  if (sum != rapidChecksum(line.substr(0, last_comma + 1)))
    return {RapidReject::kBadChecksum, "checksum does not match the characters"};
  fields = split(line.substr(0, last_comma));
  if (fields.overflow) return {RapidReject::kFieldCount, "too many fields"};
  if (fields.f[0].size() != 1) return {RapidReject::kBadType, "type field is not one letter"};
  return {};
}

RapidDecodeError parseSeq(std::string_view s, std::uint32_t& seq) {
  if (!parseUnsigned(s, seq)) return {RapidReject::kBadNumber, "seq is not an unsigned integer"};
  if (seq >= kRapidSeqModulo) return {RapidReject::kOutOfRange, "seq above 999999"};
  return {};
}

// The seven pose fields from f[first]: x, y, z in mm, then qw, qx, qy, qz. Checks numbers,
// finiteness, the wire's position range and the quaternion norm; the quaternion comes back
// normalised.
RapidDecodeError parsePose(const Fields& fields, std::size_t first, Eigen::Vector3d& position_mm,
                           Eigen::Quaterniond& orientation) {
  std::array<double, 7> v{};
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!parseDouble(fields.f[first + i], v[i]))
      return {RapidReject::kBadNumber,
              i < 3 ? "position field is not a number" : "quaternion field is not a number"};
    if (!std::isfinite(v[i]))
      return {RapidReject::kNotFinite,
              i < 3 ? "position is NaN or infinite" : "quaternion is NaN or infinite"};
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (std::abs(v[i]) > kRapidMaxAbsPosition_mm)
      return {RapidReject::kOutOfRange, "position beyond 9999.9 mm"};
  }
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (std::abs(q.norm() - 1.0) > kRapidQuaternionNormTolerance)
    return {RapidReject::kQuaternionNorm, "quaternion is not unit (|q| - 1 > 1e-3)"};
  position_mm = Eigen::Vector3d(v[0], v[1], v[2]);
  orientation = q.normalized();
  return {};
}

// The pose fields as the command and the ack write them: mm to 0.1, quaternion to 1e-5.
// "+ 0.0" turns -0.0 into 0.0 so equal poses give equal bytes.
int appendPose(RapidBuffer& out, int n, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  assert(n > 0 && p.allFinite() && q.coeffs().allFinite() && "a RAPID pose needs finite values");
  assert(p.cwiseAbs().maxCoeff() <= kRapidMaxAbsPosition_mm &&
         "a RAPID pose position does not fit the wire format");
  const auto at = static_cast<std::size_t>(n);
  const int m = std::snprintf(out.data() + at, out.size() - at,
                              "%.1f,%.1f,%.1f,%.5f,%.5f,%.5f,%.5f,", p.x() + 0.0, p.y() + 0.0,
                              p.z() + 0.0, q.w() + 0.0, q.x() + 0.0, q.y() + 0.0, q.z() + 0.0);
  return m < 0 ? m : n + m;
}

std::size_t finish(RapidBuffer& out, int n) {
  assert(n > 0 && static_cast<std::size_t>(n) + 5 <= out.size() &&
         "RAPID message body does not fit 80 characters");
  const std::size_t len = static_cast<std::size_t>(n);
  const unsigned sum = rapidChecksum(std::string_view(out.data(), len));
  const int m = std::snprintf(out.data() + len, out.size() - len, "%03u\n", sum);
  assert(m == 4);
  return len + static_cast<std::size_t>(m);
}

}  // namespace

std::string_view rejectReasonToken(RapidReject r) {
  switch (r) {
    case RapidReject::kNone:
      return "none";
    case RapidReject::kEmpty:
      return "empty";
    case RapidReject::kTooLong:
      return "toolong";
    case RapidReject::kTruncated:
      return "truncated";
    case RapidReject::kBadType:
      return "type";
    case RapidReject::kFieldCount:
      return "fields";
    case RapidReject::kBadNumber:
      return "number";
    case RapidReject::kBadChecksum:
      return "checksum";
    case RapidReject::kNotFinite:
      return "notfinite";
    case RapidReject::kOutOfRange:
      return "range";
    case RapidReject::kQuaternionNorm:
      return "quatnorm";
    case RapidReject::kOutOfWorkspace:
      return "workspace";
    case RapidReject::kDuplicate:
      return "duplicate";
    case RapidReject::kBusy:
      return "busy";
    case RapidReject::kNotAllowed:
      return "client";
    case RapidReject::kUnreachable:
      return "unreachable";
  }
  return "none";
}

bool rapidRejectMeansDamaged(RapidReject r) {
  switch (r) {
    case RapidReject::kEmpty:
    case RapidReject::kTooLong:
    case RapidReject::kTruncated:
    case RapidReject::kBadType:
    case RapidReject::kFieldCount:
    case RapidReject::kBadNumber:
    case RapidReject::kBadChecksum:
      return true;
    default:
      return false;
  }
}

bool rapidRejectEndsSession(RapidReject r) {
  return r == RapidReject::kBusy || r == RapidReject::kNotAllowed;
}

bool rapidSeqIsNewer(std::uint32_t seq, std::uint32_t last) {
  const std::uint32_t ahead = (seq + kRapidSeqModulo - last % kRapidSeqModulo) % kRapidSeqModulo;
  return ahead != 0 && ahead < kRapidSeqModulo / 2;
}

RapidReject rejectReasonFromToken(std::string_view token) {
  for (int i = 1; i <= static_cast<int>(RapidReject::kLast); ++i) {
    const auto r = static_cast<RapidReject>(i);
    if (rejectReasonToken(r) == token) return r;
  }
  return RapidReject::kNone;
}

std::uint8_t rapidChecksum(std::string_view chars) {
  unsigned sum = 0;
  for (const char c : chars) sum += static_cast<unsigned char>(c);
  return static_cast<std::uint8_t>(sum & 0xFFu);
}

std::size_t encodeCommand(const RapidCommand& cmd, RapidBuffer& out) {
  const std::uint32_t seq = cmd.seq % kRapidSeqModulo;
  int n = 0;
  if (cmd.kind == RapidCommand::Kind::kHold) {
    n = std::snprintf(out.data(), out.size(), "H,%u,", seq);
    return finish(out, n);
  }
  n = std::snprintf(out.data(), out.size(), "P,%u,", seq);
  n = appendPose(out, n, cmd.position_mm, cmd.orientation);
  return finish(out, n);
}

std::size_t encodeReply(const RapidReply& reply, RapidBuffer& out) {
  const std::uint32_t seq = reply.seq % kRapidSeqModulo;
  int n = 0;
  if (reply.kind == RapidReply::Kind::kAck) {
    n = std::snprintf(out.data(), out.size(), "A,%u,%d,", seq, reply.state_code);
    if (reply.has_pose) {
      assert(reply.state_code <= kRapidMaxPoseAckState && "an ack with a pose needs a short state");
      n = appendPose(out, n, reply.position_mm, reply.orientation);
    }
  } else {
    const std::string_view token = rejectReasonToken(reply.reason);
    n = std::snprintf(out.data(), out.size(), "R,%u,%.*s,", seq, static_cast<int>(token.size()),
                      token.data());
  }
  return finish(out, n);
}

RapidDecoded<RapidCommand> decodeCommand(std::span<const char> bytes) {
  RapidDecoded<RapidCommand> out;
  Fields fields;
  if (out.error = frame(bytes, fields); !out.ok()) return out;
  const char type = fields.f[0][0];
  if (type == 'H') {
    if (fields.count != 2) {
      out.error = {RapidReject::kFieldCount, "hold needs 2 fields before the checksum"};
      return out;
    }
    out.value.kind = RapidCommand::Kind::kHold;
    out.error = parseSeq(fields.f[1], out.value.seq);
    return out;
  }
  if (type != 'P') {
    out.error = {RapidReject::kBadType, "command type is not 'P' or 'H'"};
    return out;
  }
  if (fields.count != 9) {
    out.error = {RapidReject::kFieldCount, "pose needs 9 fields before the checksum"};
    return out;
  }
  if (out.error = parseSeq(fields.f[1], out.value.seq); !out.ok()) return out;
  out.error = parsePose(fields, 2, out.value.position_mm, out.value.orientation);
  return out;
}

std::optional<std::uint32_t> rapidPeekSeq(std::span<const char> bytes) {
  const std::string_view all(bytes.data(), std::min(bytes.size(), kRapidMaxMessageChars));
  const std::size_t first = all.find(',');
  if (first == std::string_view::npos) return std::nullopt;
  const std::size_t second = all.find(',', first + 1);
  if (second == std::string_view::npos) return std::nullopt;
  std::uint32_t seq = 0;
  if (parseSeq(all.substr(first + 1, second - first - 1), seq).reason != RapidReject::kNone)
    return std::nullopt;
  return seq;
}

RapidDecoded<RapidReply> decodeReply(std::span<const char> bytes) {
  RapidDecoded<RapidReply> out;
  Fields fields;
  if (out.error = frame(bytes, fields); !out.ok()) return out;
  const char type = fields.f[0][0];
  if (type != 'A' && type != 'R') {
    out.error = {RapidReject::kBadType, "reply type is not 'A' or 'R'"};
    return out;
  }
  // An ack has 3 fields (an older controller module) or 10 (with the measured pose).
  const bool pose_ack = type == 'A' && fields.count == 10;
  if (fields.count != 3 && !pose_ack) {
    out.error = {RapidReject::kFieldCount, type == 'A'
                                               ? "ack needs 3 or 10 fields before the checksum"
                                               : "reject needs 3 fields before the checksum"};
    return out;
  }
  if (out.error = parseSeq(fields.f[1], out.value.seq); !out.ok()) return out;
  if (type == 'A') {
    out.value.kind = RapidReply::Kind::kAck;
    if (!parseInt(fields.f[2], out.value.state_code) || out.value.state_code < 0) {
      out.error = {RapidReject::kBadNumber, "ack state is not a non-negative integer"};
      return out;
    }
    if (!pose_ack) return out;
    if (out.value.state_code > kRapidMaxPoseAckState) {
      out.error = {RapidReject::kOutOfRange, "ack state above 99999 beside a pose"};
      return out;
    }
    const RapidDecodeError pose_error =
        parsePose(fields, 3, out.value.position_mm, out.value.orientation);
    // A field that is no number is a malformed line; a number that is no usable pose only
    // costs the pose.
    if (pose_error.reason == RapidReject::kBadNumber) {
      out.error = pose_error;
      return out;
    }
    out.value.has_pose = !pose_error.rejected();
    out.value.pose_error = pose_error;
    if (!out.value.has_pose) {
      out.value.position_mm = Eigen::Vector3d::Zero();
      out.value.orientation = Eigen::Quaterniond::Identity();
    }
    return out;
  }
  out.value.kind = RapidReply::Kind::kReject;
  out.value.reason = rejectReasonFromToken(fields.f[2]);
  if (out.value.reason == RapidReject::kNone)
    out.error = {RapidReject::kBadType, "reject reason is not a known token"};
  return out;
}

bool insideWorkspace(const Eigen::Vector3d& p_mm, const WorkspaceBox& ws) {
  return (p_mm.array() >= ws.min_mm.array()).all() && (p_mm.array() <= ws.max_mm.array()).all();
}

}  // namespace periscope::robotlink
