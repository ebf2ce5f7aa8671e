// core/src/mcap/mcap_sink.cpp — rows to MCAP messages on the writer thread.
#include "core/src/mcap/mcap_sink.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>

#include <algorithm>

#include "core/src/mcap/mcap_parts.h"
#include "core/src/mcap/telemetry_messages.h"
#include "core/src/mcap/telemetry_schemas.h"

namespace periscope::core::mcap {
namespace {
namespace pb = google::protobuf;

// One message of a core/proto type, filled by field name: for the few messages the sink makes
// itself (/tf, /run/config).
class Fields {
 public:
  explicit Fields(pb::Message* m) : m_(m) {}
  Fields sub(const char* name) {
    return Fields(m_->GetReflection()->MutableMessage(m_, field(name)));
  }
  void setDouble(const char* name, double v) { m_->GetReflection()->SetDouble(m_, field(name), v); }
  void setString(const char* name, const std::string& v) {
    m_->GetReflection()->SetString(m_, field(name), v);
  }
  void setTime(const char* name, TimestampNs t) {
    Fields ts = sub(name);
    ts.m_->GetReflection()->SetInt64(ts.m_, ts.field("seconds"), t / 1'000'000'000);
    ts.m_->GetReflection()->SetInt32(ts.m_, ts.field("nanos"),
                                     static_cast<std::int32_t>(t % 1'000'000'000));
  }

 private:
  const pb::FieldDescriptor* field(const char* name) const {
    return m_->GetDescriptor()->FindFieldByName(name);
  }
  pb::Message* m_;
};

// A reusable message of a core/proto type.
struct OwnMessage {
  explicit OwnMessage(std::string_view type) : descriptor(telemetryType(type)) {
    if (descriptor) message.reset(factory.GetPrototype(descriptor)->New());
  }
  const pb::Descriptor* descriptor;
  pb::DynamicMessageFactory factory;
  std::unique_ptr<pb::Message> message;
};

// The Foxglove views of a pose stream, at the reduced rate: a /tf frame (parent -> child) and
// a foxglove.PoseInFrame topic in the parent frame.
struct TransformSource {
  std::string_view stream, parent, child, pose_topic;
};
constexpr TransformSource kTransforms[] = {{"head_pose", "hmd", "head", "/3d/head"},
                                           {"robot_state", "base", "camera", "/3d/camera"}};

class McapSink final : public TelemetrySink {
 public:
  McapSink(std::unique_ptr<McapParts> writer, McapSinkOptions options)
      : writer_(std::move(writer)), options_(options) {}

  Status addStream(std::size_t index, const std::string& name,
                   const std::vector<std::string>& columns) override;
  void write(std::size_t index, const TelemetryRow& row) override;
  void afterDrain(TimestampNs now_ns) override {
    if (!writer_->chunkEmpty() && now_ns - chunk_opened_ns_ >= options_.chunk_period_ns) {
      check(writer_->closeChunk());
    }
  }
  void flush() override { check(writer_->closeChunk()); }
  void writeRunConfig(const std::string& toml) override;
  void writeMetadata(const std::string& name,
                     const std::map<std::string, std::string>& values) override {
    check(writer_->addMetadata(name, StringMap(values.begin(), values.end())));
  }
  void close(const std::vector<TelemetryStreamStats>& stats) override;

  std::uint64_t written(std::size_t index) const override {
    return index < streams_.size() ? writer_->writtenCount(streams_[index].channel) : 0;
  }
  std::uint64_t bytesWritten() const override { return writer_->bytesWritten(); }
  const std::string& failure() const override { return failure_; }

 private:
  struct Stream {
    std::unique_ptr<StreamMessages> messages;
    std::uint16_t channel = 0;
    const TransformSource* transform = nullptr;
    std::uint16_t pose_channel = 0;  // its foxglove.PoseInFrame topic
    TimestampNs last_transform_ns = 0;
  };

  void check(const Status& st) {
    if (!st && failure_.empty()) failure_ = st.error().message;
  }
  // Schema and channel ids: one each per channel, in order (ids start at 1).
  Status addChannel(const Schema& schema, const std::string& topic, StringMap metadata,
                    std::uint16_t& id);
  void message(std::uint16_t channel, std::uint64_t time, const std::string& bytes) {
    if (writer_->chunkEmpty()) chunk_opened_ns_ = Clock::nowNs();
    check(writer_->addMessage(
        channel, time,
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                      bytes.size())));
  }
  void writeTransform(Stream& s, const TelemetryRow& row, std::uint64_t time);
  Status addFoxgloveViews(Stream& s);
  Schema ownSchema(const OwnMessage& m);

  std::unique_ptr<McapParts> writer_;
  McapSinkOptions options_;
  std::vector<Stream> streams_;
  std::uint16_t next_id_ = 1;
  std::uint16_t tf_channel_ = 0;
  TimestampNs chunk_opened_ns_ = 0;
  std::string bytes_;
  std::string failure_;
  OwnMessage transform_{"foxglove.FrameTransform"};
  OwnMessage pose_in_frame_{"foxglove.PoseInFrame"};
  OwnMessage run_config_{"periscope.telemetry.RunConfig"};
};

Status McapSink::addChannel(const Schema& schema, const std::string& topic, StringMap metadata,
                            std::uint16_t& id) {
  if (next_id_ == 0xFFFF) return Error{"too many telemetry channels"};
  id = next_id_++;
  Schema s = schema;
  s.id = id;
  Channel c;
  c.id = id;
  c.schema_id = id;
  c.topic = topic;
  c.message_encoding = "protobuf";
  c.metadata = std::move(metadata);
  return writer_->addChannel(std::move(s), std::move(c));
}

Schema McapSink::ownSchema(const OwnMessage& m) {
  Schema s;
  s.name = m.descriptor->full_name();
  s.encoding = "protobuf";
  s.data = fileDescriptorSet(m.descriptor);
  return s;
}

Status McapSink::addStream(std::size_t index, const std::string& name,
                           const std::vector<std::string>& columns) {
  if (!failure_.empty()) return Error{failure_};
  auto messages = StreamMessages::forStream(name, columns);
  if (!messages) return messages.error();
  Stream s;
  s.messages = std::move(*messages);
  if (auto st = addChannel(s.messages->schema(0), s.messages->topic(),
                           s.messages->channelMetadata(), s.channel);
      !st) {
    return st;
  }
  static const std::vector<std::string> kPoseColumns{"time_ns", "x_mm", "y_mm", "z_mm",
                                                     "qw",      "qx",   "qy",   "qz"};
  const bool has_pose = columns.size() >= kPoseColumns.size() &&
                        std::equal(kPoseColumns.begin(), kPoseColumns.end(), columns.begin());
  for (const auto& t : kTransforms) {
    if (t.stream == name && has_pose && options_.transform_period_ns > 0) s.transform = &t;
  }
  if (auto st = addFoxgloveViews(s); !st) return st;
  if (streams_.size() <= index) streams_.resize(index + 1);
  streams_[index] = std::move(s);
  return {};
}

void McapSink::write(std::size_t index, const TelemetryRow& row) {
  if (!failure_.empty()) return;
  Stream& s = streams_[index];
  const std::uint64_t time = s.messages->encode(row, bytes_);
  message(s.channel, time, bytes_);
  if (s.transform) writeTransform(s, row, time);
}

Status McapSink::addFoxgloveViews(Stream& s) {
  if (s.transform && (!transform_.message || !pose_in_frame_.message)) {
    s.transform = nullptr;  // a build without the types
  }
  if (!s.transform) return {};
  if (tf_channel_ == 0) {
    if (auto st = addChannel(ownSchema(transform_), "/tf", {}, tf_channel_); !st) return st;
  }
  return addChannel(ownSchema(pose_in_frame_), std::string(s.transform->pose_topic), {},
                    s.pose_channel);
}

// The row's pose (time_ns, x_mm..z_mm, qw..qz in its first 8 columns, as head_pose and
// robot_state have them) as a FrameTransform and a PoseInFrame, at most once per transform
// period: what Foxglove's 3D panel draws. The full-rate samples are on the stream's own topic.
void McapSink::writeTransform(Stream& s, const TelemetryRow& row, std::uint64_t time) {
  const auto t = static_cast<TimestampNs>(time);
  if (row.count < 8 ||
      (s.last_transform_ns != 0 && t - s.last_transform_ns < options_.transform_period_ns)) {
    return;
  }
  s.last_transform_ns = t;
  auto real = [&](int i) {
    const auto& v = row.values[static_cast<std::size_t>(i)];
    return v.kind == TelemetryValue::Kind::kInt ? static_cast<double>(v.i) : v.r;
  };
  transform_.message->Clear();
  Fields tf(transform_.message.get());
  tf.setTime("timestamp", t);
  tf.setString("parent_frame_id", std::string(s.transform->parent));
  tf.setString("child_frame_id", std::string(s.transform->child));
  Fields translation = tf.sub("translation"), rotation = tf.sub("rotation");
  translation.setDouble("x", real(1) / 1000.0);
  translation.setDouble("y", real(2) / 1000.0);
  translation.setDouble("z", real(3) / 1000.0);
  rotation.setDouble("w", real(4));
  rotation.setDouble("x", real(5));
  rotation.setDouble("y", real(6));
  rotation.setDouble("z", real(7));
  transform_.message->SerializeToString(&bytes_);
  message(tf_channel_, time, bytes_);

  pose_in_frame_.message->Clear();
  Fields pif(pose_in_frame_.message.get());
  pif.setTime("timestamp", t);
  pif.setString("frame_id", std::string(s.transform->parent));
  Fields pose = pif.sub("pose");
  Fields position = pose.sub("position"), orientation = pose.sub("orientation");
  position.setDouble("x", real(1) / 1000.0);
  position.setDouble("y", real(2) / 1000.0);
  position.setDouble("z", real(3) / 1000.0);
  orientation.setDouble("w", real(4));
  orientation.setDouble("x", real(5));
  orientation.setDouble("y", real(6));
  orientation.setDouble("z", real(7));
  pose_in_frame_.message->SerializeToString(&bytes_);
  message(s.pose_channel, time, bytes_);
}

void McapSink::writeRunConfig(const std::string& toml) {
  if (!failure_.empty() || !run_config_.message) return;
  std::uint16_t channel = 0;
  check(addChannel(ownSchema(run_config_), "/run/config", {}, channel));
  if (!failure_.empty()) return;
  const TimestampNs now = Clock::nowNs();
  run_config_.message->Clear();
  Fields msg(run_config_.message.get());
  msg.setTime("timestamp", now);
  msg.setString("toml", toml);
  run_config_.message->SerializeToString(&bytes_);
  if (writer_->chunkEmpty()) chunk_opened_ns_ = now;
  check(writer_->addRepeatedMessage(
      channel, static_cast<std::uint64_t>(now),
      std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes_.data()),
                                    bytes_.size())));
}

void McapSink::close(const std::vector<TelemetryStreamStats>& stats) {
  // The summary counts written rows, so the last chunk goes first.
  check(writer_->closeChunk());
  StringMap summary;
  for (std::size_t i = 0; i < stats.size(); ++i) {
    summary[stats[i].name + ".accepted_count"] = std::to_string(stats[i].accepted);
    summary[stats[i].name + ".dropped_count"] = std::to_string(stats[i].dropped);
    summary[stats[i].name + ".written_count"] = std::to_string(written(i));
  }
  check(writer_->addMetadata("telemetry_summary", summary));
  check(writer_->finish());
}

}  // namespace

Result<std::unique_ptr<TelemetrySink>> makeMcapSink(const std::filesystem::path& directory,
                                                    McapSinkOptions options) {
  McapPartsOptions w;
  w.zstd_level = options.zstd_level;
  w.max_file_bytes = options.max_file_bytes;
  w.min_free_bytes = options.min_free_bytes;
  auto writer = McapParts::create(directory, w);
  if (!writer) return writer.error();
  return std::unique_ptr<TelemetrySink>(new McapSink(std::move(*writer), options));
}

}  // namespace periscope::core::mcap
