// core/src/mcap/telemetry_messages.h — how one telemetry stream's rows become protobuf messages
// on an MCAP channel, and back: the stream's topic, its message type (core/proto/), and which
// field carries each column.
//
// A column goes into the field of the same name or, where the message has none, into its
// fixed-point field (x_mm into x_um, qw into qw_e6, *_deg into *_udeg, *_ms into *_ns, a time
// *_ns into *_rel_ns relative to the log time: core/proto/periscope/telemetry.proto). Two older
// conventions are still read: `time_ns` into a `timestamp` field (google.protobuf.Timestamp),
// and x_mm..z_mm, qw..qz into a `pose` field (foxglove.Pose: metres). A stream this table does
// not know, or whose columns do not fit its message, gets a message type built from its column
// names.
//
// Threads: one owner; encode and decode reuse one message.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"
#include "core/src/mcap/mcap_records.h"
#include "core/telemetry.h"

namespace google::protobuf {
class Descriptor;
}

namespace periscope::core::mcap {

class StreamMessages {
 public:
  // Writer side: the stream's message type from core/proto/ (or one built from its columns).
  static Result<std::unique_ptr<StreamMessages>> forStream(std::string_view stream,
                                                           std::span<const std::string> columns);
  // Reader side: the message type from the file's own schema, the columns from the channel's
  // metadata. Hostile schemas fail here, with a reason.
  static Result<std::unique_ptr<StreamMessages>> fromChannel(const Schema& schema,
                                                             const Channel& channel);
  ~StreamMessages();

  const std::string& stream() const { return stream_; }
  const std::string& topic() const { return topic_; }
  const std::vector<std::string>& columns() const { return columns_; }
  // Schema record content (protobuf encoding: a FileDescriptorSet) and the channel metadata
  // that carries the stream name and its columns.
  Schema schema(std::uint16_t id) const;
  StringMap channelMetadata() const;

  // Serializes `row` into `out`; returns the row's time (its time column, clamped at 0).
  std::uint64_t encode(const TelemetryRow& row, std::string& out);
  // Fills one value per column (`log_time`: the message's, which fixed-point times are
  // relative to); false if the bytes do not parse as the message.
  bool decode(std::span<const std::uint8_t> bytes, std::uint64_t log_time,
              std::vector<TelemetryValue>& row);
  // The string field `field` of the message in `bytes` (empty if none or unreadable).
  std::string decodeString(std::span<const std::uint8_t> bytes, const std::string& field);

 private:
  struct Impl;
  explicit StreamMessages(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string stream_, topic_;
  std::vector<std::string> columns_;
};

// A Schema record's data for protobuf: the FileDescriptorSet of the type's file and its imports.
Bytes fileDescriptorSet(const google::protobuf::Descriptor* type);

// The topic a stream is written on ("/head/pose" for head_pose; "/<stream>" for others).
std::string topicForStream(std::string_view stream);

}  // namespace periscope::core::mcap
