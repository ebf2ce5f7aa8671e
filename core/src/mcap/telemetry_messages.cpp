// core/src/mcap/telemetry_messages.cpp — rows to protobuf messages by reflection: each column
// bound once to a field path, so the .proto files stay the one place a stream's fields live.
#include "core/src/mcap/telemetry_messages.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>

#include <cmath>
#include <limits>
#include <set>

#include "core/clock.h"
#include "core/src/mcap/telemetry_schemas.h"

namespace periscope::core::mcap {
namespace pb = google::protobuf;
namespace {

struct KnownStream {
  std::string_view stream, topic;
  std::string_view message;      // its type in core/proto/
  std::string_view frame_id;     // the frame_id field's value, where the message has one
  std::string_view time_column;  // the message's log time
};

const KnownStream kKnownStreams[] = {
    {"head_pose", "/head/pose", "periscope.telemetry.HeadPose", "", "time_ns"},
    {"robot_target", "/robot/target", "periscope.telemetry.RobotTarget", "", "time_ns"},
    {"robot_state", "/robot/state", "periscope.telemetry.RobotState", "", "time_ns"},
    {"commands", "/robot/command", "periscope.telemetry.RobotCommand", "", "send_ns"},
    {"frames", "/display/frame", "periscope.telemetry.DisplayFrame", "", "swap_ns"},
    {"capture", "/camera/capture", "periscope.telemetry.CameraCapture", "", "capture_ns"},
    {"audio", "/audio/status", "periscope.telemetry.AudioStatus", "", "time_ns"},
    {"network", "/network/status", "periscope.telemetry.NetworkStatus", "", "time_ns"},
};

const KnownStream* knownStream(std::string_view stream) {
  for (const auto& k : kKnownStreams) {
    if (k.stream == stream) return &k;
  }
  return nullptr;
}

// One column's place in the message: nested message fields, then a scalar (or a Timestamp).
struct Binding {
  std::vector<const pb::FieldDescriptor*> path;
  bool timestamp = false;
  double divisor = 1.0;  // stored = value / divisor (millimetres into metres)
  // Fixed point (an integer field for a real or time column): stored = round(value * scale)
  // - (relative ? log time : 0).
  bool fixed = false;
  double scale = 1.0;
  bool relative = false;
};

// The fixed-point field names of a column (core/proto/periscope/telemetry.proto): the field's
// name and the column's value times what it holds.
struct FixedName {
  std::string field;
  double scale;
  bool relative;
};

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() > suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

FixedName fixedName(std::string_view column) {
  const auto base = [&](std::size_t n) { return std::string(column.substr(0, column.size() - n)); };
  if (endsWith(column, "_ns")) return {base(3) + "_rel_ns", 1.0, true};
  if (endsWith(column, "_mm")) return {base(3) + "_um", 1e3, false};
  if (endsWith(column, "_deg")) return {base(4) + "_udeg", 1e6, false};
  if (endsWith(column, "_ms")) return {base(3) + "_ns", 1e6, false};
  return {std::string(column) + "_e6", 1e6, false};
}

bool isInteger(const pb::FieldDescriptor* f) {
  const auto t = f->cpp_type();
  return t == pb::FieldDescriptor::CPPTYPE_INT64 || t == pb::FieldDescriptor::CPPTYPE_INT32;
}

const pb::FieldDescriptor* messageField(const pb::Descriptor* d, const char* name,
                                        std::string_view type) {
  const auto* f = d->FindFieldByName(name);
  if (!f || f->is_repeated() || f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) {
    return nullptr;
  }
  return f->message_type()->full_name() == type ? f : nullptr;
}

bool isScalar(const pb::FieldDescriptor* f) {
  if (!f || f->is_repeated()) return false;
  const auto t = f->cpp_type();
  return t != pb::FieldDescriptor::CPPTYPE_MESSAGE && t != pb::FieldDescriptor::CPPTYPE_STRING;
}

// The pose convention: x_mm..z_mm into pose.position (metres), qw..qz into pose.orientation.
bool bindPose(const pb::Descriptor* d, std::string_view column, Binding& b) {
  static const std::pair<std::string_view, std::pair<const char*, const char*>> kPose[] = {
      {"x_mm", {"position", "x"}},  {"y_mm", {"position", "y"}},  {"z_mm", {"position", "z"}},
      {"qw", {"orientation", "w"}}, {"qx", {"orientation", "x"}}, {"qy", {"orientation", "y"}},
      {"qz", {"orientation", "z"}}};
  const auto* pose = messageField(d, "pose", "foxglove.Pose");
  if (!pose) return false;
  for (const auto& [name, where] : kPose) {
    if (name != column) continue;
    const auto* part = pose->message_type()->FindFieldByName(where.first);
    if (!part || part->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) return false;
    const auto* leaf = part->message_type()->FindFieldByName(where.second);
    if (!isScalar(leaf)) return false;
    b.path = {pose, part, leaf};
    b.divisor = where.first == std::string_view("position") ? 1000.0 : 1.0;
    return true;
  }
  return false;
}

// A protobuf identifier for a column or stream name.
std::string identifier(std::string_view name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0]))) out = "c_" + out;
  return out;
}

bool bindColumn(const pb::Descriptor* d, std::string_view column, Binding& b) {
  b = {};
  if (column == "time_ns") {
    if (const auto* ts = messageField(d, "timestamp", "google.protobuf.Timestamp")) {
      b.path = {ts};
      b.timestamp = true;
      return true;
    }
  }
  if (bindPose(d, column, b)) return true;
  if (const auto* f = d->FindFieldByName(identifier(column)); isScalar(f)) {
    b.path = {f};
    return true;
  }
  const FixedName fixed = fixedName(column);
  const auto* f = d->FindFieldByName(fixed.field);
  if (!isScalar(f) || !isInteger(f)) return false;
  b.path = {f};
  b.fixed = true;
  b.scale = fixed.scale;
  b.relative = fixed.relative;
  return true;
}

bool isIntegerColumn(std::string_view c) {
  for (std::string_view suffix : {"_ns", "_index", "_count", "_flag", "_code"}) {
    if (c.size() >= suffix.size() && c.substr(c.size() - suffix.size()) == suffix) return true;
  }
  return false;
}

// A message type for a stream core/proto/ does not describe: one field per column, sint64 for
// times, indices, counts, flags and codes, double for the rest.
pb::FileDescriptorProto genericFile(std::string_view stream, std::span<const std::string> cols) {
  pb::FileDescriptorProto file;
  file.set_name("periscope/generic/" + identifier(stream) + ".proto");
  file.set_package("periscope.telemetry.generic");
  file.set_syntax("proto3");
  auto* msg = file.add_message_type();
  msg->set_name(identifier(stream));
  std::set<std::string> used;
  for (std::size_t i = 0; i < cols.size(); ++i) {
    auto* f = msg->add_field();
    std::string name = identifier(cols[i]);
    if (!used.insert(name).second) name += "_" + std::to_string(i);
    f->set_name(name);
    f->set_number(static_cast<int>(i + 1));
    f->set_label(pb::FieldDescriptorProto::LABEL_OPTIONAL);
    f->set_type(isIntegerColumn(cols[i]) ? pb::FieldDescriptorProto::TYPE_SINT64
                                         : pb::FieldDescriptorProto::TYPE_DOUBLE);
  }
  return file;
}

// The file and everything it imports, imports first: what a reader needs to build the type.
void addFileAndDeps(const pb::FileDescriptor* f, std::set<std::string>& seen,
                    pb::FileDescriptorSet& set) {
  if (!seen.insert(f->name()).second) return;
  for (int i = 0; i < f->dependency_count(); ++i) addFileAndDeps(f->dependency(i), seen, set);
  f->CopyTo(set.add_file());
}

std::int64_t asInt(const TelemetryValue& v) {
  if (v.kind == TelemetryValue::Kind::kInt) return v.i;
  return std::isfinite(v.r) ? static_cast<std::int64_t>(v.r) : 0;
}
double asReal(const TelemetryValue& v) {
  return v.kind == TelemetryValue::Kind::kInt ? static_cast<double>(v.i) : v.r;
}

}  // namespace

struct StreamMessages::Impl {
  std::unique_ptr<pb::DescriptorPool> pool;  // null for core/proto's types (telemetry_schemas.h)
  std::unique_ptr<pb::DynamicMessageFactory> factory;
  const pb::Descriptor* descriptor = nullptr;
  std::unique_ptr<pb::Message> message;
  std::vector<Binding> bindings;
  const pb::FieldDescriptor* frame_id = nullptr;
  std::string frame_id_value;
  int time_column = -1;

  bool bindAll(std::span<const std::string> columns) {
    bindings.resize(columns.size());
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (!bindColumn(descriptor, columns[i], bindings[i])) return false;
    }
    return true;
  }

  void makeMessage() {
    if (!factory) factory = std::make_unique<pb::DynamicMessageFactory>();
    message.reset(factory->GetPrototype(descriptor)->New());
  }

  void set(const Binding& b, const TelemetryValue& v, std::uint64_t log_time);
  TelemetryValue get(const Binding& b, std::uint64_t log_time) const;
};

constexpr std::int64_t kPlusInfinity = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kMinusInfinity = std::numeric_limits<std::int64_t>::min();

// A fixed-point value; false for NaN (the field is left absent). Infinities and values beyond
// the integer's range are kept as the integer's extremes.
bool toFixed(const Binding& b, const TelemetryValue& v, std::uint64_t log_time, std::int64_t& out) {
  if (b.relative) {
    out = static_cast<std::int64_t>(static_cast<std::uint64_t>(asInt(v)) - log_time);
    return true;
  }
  const double x = asReal(v) * b.scale;
  if (std::isnan(x)) return false;
  if (x >= 9.2e18) {
    out = kPlusInfinity;
  } else if (x <= -9.2e18) {
    out = kMinusInfinity;
  } else {
    out = std::llround(x);
  }
  return true;
}

TelemetryValue fromFixed(const Binding& b, std::int64_t stored, std::uint64_t log_time) {
  if (b.relative) {
    return TelemetryValue(static_cast<std::int64_t>(static_cast<std::uint64_t>(stored) + log_time));
  }
  if (stored == kPlusInfinity) return TelemetryValue(std::numeric_limits<double>::infinity());
  if (stored == kMinusInfinity) return TelemetryValue(-std::numeric_limits<double>::infinity());
  return TelemetryValue(static_cast<double>(stored) / b.scale);
}

void setFixed(pb::Message* m, const pb::FieldDescriptor* f, const Binding& b,
              const TelemetryValue& v, std::uint64_t log_time) {
  std::int64_t stored = 0;
  if (!toFixed(b, v, log_time, stored)) {
    if (!f->has_presence()) m->GetReflection()->SetInt64(m, f, 0);  // no way to say NaN
    return;
  }
  if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_INT32) {
    m->GetReflection()->SetInt32(m, f, static_cast<std::int32_t>(stored));
  } else {
    m->GetReflection()->SetInt64(m, f, stored);
  }
}

TelemetryValue getFixed(const pb::Message& m, const pb::FieldDescriptor* f, const Binding& b,
                        std::uint64_t log_time) {
  const auto* r = m.GetReflection();
  if (f->has_presence() && !r->HasField(m, f)) {
    return TelemetryValue(std::numeric_limits<double>::quiet_NaN());
  }
  const std::int64_t stored =
      f->cpp_type() == pb::FieldDescriptor::CPPTYPE_INT32 ? r->GetInt32(m, f) : r->GetInt64(m, f);
  return fromFixed(b, stored, log_time);
}

void StreamMessages::Impl::set(const Binding& b, const TelemetryValue& v, std::uint64_t log_time) {
  pb::Message* m = message.get();
  for (std::size_t i = 0; i + 1 < b.path.size(); ++i) {
    m = m->GetReflection()->MutableMessage(m, b.path[i]);
  }
  const auto* f = b.path.back();
  const auto* r = m->GetReflection();
  if (b.fixed) return setFixed(m, f, b, v, log_time);
  if (b.timestamp) {
    pb::Message* ts = r->MutableMessage(m, f);
    const std::int64_t ns = asInt(v);
    std::int64_t s = ns / 1000000000, n = ns % 1000000000;
    if (n < 0) --s, n += 1000000000;  // Timestamp's nanos are never negative
    ts->GetReflection()->SetInt64(ts, ts->GetDescriptor()->field(0), s);
    ts->GetReflection()->SetInt32(ts, ts->GetDescriptor()->field(1), static_cast<std::int32_t>(n));
    return;
  }
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      r->SetInt32(m, f, static_cast<int>(asInt(v)));
      break;
    case pb::FieldDescriptor::CPPTYPE_INT64:
      r->SetInt64(m, f, asInt(v));
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      r->SetUInt32(m, f, static_cast<std::uint32_t>(asInt(v)));
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      r->SetUInt64(m, f, static_cast<std::uint64_t>(asInt(v)));
      break;
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      r->SetBool(m, f, asInt(v) != 0);
      break;
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      r->SetEnumValue(m, f, static_cast<int>(asInt(v)));
      break;
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      r->SetFloat(m, f, static_cast<float>(asReal(v) / b.divisor));
      break;
    default:
      r->SetDouble(m, f, asReal(v) / b.divisor);
      break;
  }
}

TelemetryValue StreamMessages::Impl::get(const Binding& b, std::uint64_t log_time) const {
  const pb::Message* m = message.get();
  for (std::size_t i = 0; i + 1 < b.path.size(); ++i) {
    m = &m->GetReflection()->GetMessage(*m, b.path[i]);
  }
  const auto* f = b.path.back();
  const auto* r = m->GetReflection();
  if (b.fixed) return getFixed(*m, f, b, log_time);
  if (b.timestamp) {
    const pb::Message& ts = r->GetMessage(*m, f);
    const auto* tr = ts.GetReflection();
    const auto* td = ts.GetDescriptor();
    const std::int64_t s = tr->GetInt64(ts, td->field(0));
    const std::int64_t n = tr->GetInt32(ts, td->field(1));
    return TelemetryValue(s * 1000000000 + n);
  }
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return TelemetryValue(r->GetInt32(*m, f));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return TelemetryValue(r->GetInt64(*m, f));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return TelemetryValue(r->GetUInt32(*m, f));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return TelemetryValue(r->GetUInt64(*m, f));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return TelemetryValue(r->GetBool(*m, f));
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return TelemetryValue(r->GetEnumValue(*m, f));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return TelemetryValue(static_cast<double>(r->GetFloat(*m, f)) * b.divisor);
    default:
      return TelemetryValue(r->GetDouble(*m, f) * b.divisor);
  }
}

StreamMessages::StreamMessages(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StreamMessages::~StreamMessages() = default;

std::string topicForStream(std::string_view stream) {
  if (const auto* k = knownStream(stream)) return std::string(k->topic);
  return "/" + std::string(stream);
}

Result<std::unique_ptr<StreamMessages>> StreamMessages::forStream(
    std::string_view stream, std::span<const std::string> columns) {
  auto impl = std::make_unique<Impl>();
  const KnownStream* known = knownStream(stream);
  if (known) impl->descriptor = telemetryType(known->message);
  if (!impl->descriptor || !impl->bindAll(columns)) {
    impl->pool = std::make_unique<pb::DescriptorPool>();
    const auto* file = impl->pool->BuildFile(genericFile(stream, columns));
    if (!file) return Error{"telemetry stream '" + std::string(stream) + "': no message type"};
    impl->descriptor = file->message_type(0);
    impl->factory = std::make_unique<pb::DynamicMessageFactory>(impl->pool.get());
    if (!impl->bindAll(columns)) {
      return Error{"telemetry stream '" + std::string(stream) + "': columns do not bind"};
    }
    known = nullptr;  // its frame and time column belong to the known layout
  }
  impl->makeMessage();
  if (known && !known->frame_id.empty()) {
    impl->frame_id = impl->descriptor->FindFieldByName("frame_id");
    impl->frame_id_value = std::string(known->frame_id);
  }
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const bool is_time = known ? columns[i] == known->time_column
                               : columns[i].size() > 3 && columns[i].ends_with("_ns");
    if (is_time) {
      impl->time_column = static_cast<int>(i);
      break;
    }
  }
  auto out = std::unique_ptr<StreamMessages>(new StreamMessages(std::move(impl)));
  out->stream_ = std::string(stream);
  out->topic_ = topicForStream(stream);
  out->columns_.assign(columns.begin(), columns.end());
  return out;
}

namespace {

// The type's own file cut down to that one message and the imports its fields use, after
// those imports: each channel's schema record carries what its type needs, not every stream's
// message of periscope/telemetry.proto (a dozen schemas, each twice in the file). A type that
// uses another message of its own file keeps the whole file.
void addTypeFile(const pb::Descriptor* type, std::set<std::string>& seen,
                 pb::FileDescriptorSet& set) {
  std::set<const pb::FileDescriptor*> used;
  for (int i = 0; i < type->field_count(); ++i) {
    const auto* f = type->field(i);
    const pb::FileDescriptor* from = f->message_type() ? f->message_type()->file()
                                     : f->enum_type()  ? f->enum_type()->file()
                                                       : nullptr;
    if (from == type->file()) return addFileAndDeps(type->file(), seen, set);
    if (from) used.insert(from);
  }
  for (const auto* f : used) addFileAndDeps(f, seen, set);
  pb::FileDescriptorProto file;
  type->file()->CopyTo(&file);
  file.clear_message_type();
  file.clear_enum_type();
  file.clear_service();
  file.clear_extension();
  file.clear_dependency();
  file.clear_public_dependency();
  file.clear_weak_dependency();
  type->CopyTo(file.add_message_type());
  for (const auto* f : used) file.add_dependency(f->name());
  seen.insert(file.name());
  *set.add_file() = std::move(file);
}

}  // namespace

Bytes fileDescriptorSet(const pb::Descriptor* type) {
  pb::FileDescriptorSet set;
  std::set<std::string> seen;
  if (type->containing_type()) {
    addFileAndDeps(type->file(), seen, set);  // a nested type: its file whole
  } else {
    addTypeFile(type, seen, set);
  }
  const std::string bytes = set.SerializeAsString();
  return Bytes(bytes.begin(), bytes.end());
}

Schema StreamMessages::schema(std::uint16_t id) const {
  Schema s;
  s.id = id;
  s.name = impl_->descriptor->full_name();
  s.encoding = "protobuf";
  s.data = fileDescriptorSet(impl_->descriptor);
  return s;
}

StringMap StreamMessages::channelMetadata() const {
  std::string cols;
  for (const auto& c : columns_) cols += (cols.empty() ? "" : ",") + c;
  return {{"stream", stream_}, {"columns", cols}};
}

std::uint64_t StreamMessages::encode(const TelemetryRow& row, std::string& out) {
  impl_->message->Clear();
  const std::size_t n = std::min<std::size_t>(row.count, impl_->bindings.size());
  const std::int64_t t = impl_->time_column >= 0 && static_cast<std::size_t>(impl_->time_column) < n
                             ? asInt(row.values[static_cast<std::size_t>(impl_->time_column)])
                             : Clock::nowNs();
  const std::uint64_t log_time = t > 0 ? static_cast<std::uint64_t>(t) : 0;
  for (std::size_t i = 0; i < n; ++i) impl_->set(impl_->bindings[i], row.values[i], log_time);
  if (impl_->frame_id) {
    impl_->message->GetReflection()->SetString(impl_->message.get(), impl_->frame_id,
                                               impl_->frame_id_value);
  }
  out.clear();
  impl_->message->SerializeToString(&out);
  return log_time;
}

std::string StreamMessages::decodeString(std::span<const std::uint8_t> bytes,
                                         const std::string& field) {
  impl_->message->Clear();
  const auto* f = impl_->descriptor->FindFieldByName(field);
  if (!f || f->is_repeated() || f->cpp_type() != pb::FieldDescriptor::CPPTYPE_STRING ||
      bytes.size() > static_cast<std::size_t>(INT32_MAX) ||
      !impl_->message->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return {};
  }
  return impl_->message->GetReflection()->GetString(*impl_->message, f);
}

bool StreamMessages::decode(std::span<const std::uint8_t> bytes, std::uint64_t log_time,
                            std::vector<TelemetryValue>& row) {
  impl_->message->Clear();
  if (bytes.size() > static_cast<std::size_t>(INT32_MAX) ||
      !impl_->message->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return false;
  }
  row.resize(impl_->bindings.size());
  for (std::size_t i = 0; i < row.size(); ++i) row[i] = impl_->get(impl_->bindings[i], log_time);
  return true;
}

namespace {

std::vector<std::string> splitColumns(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size() && !s.empty()) {
    const std::size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

Result<std::unique_ptr<StreamMessages>> StreamMessages::fromChannel(const Schema& schema,
                                                                    const Channel& channel) {
  const std::string what = "channel '" + channel.topic + "'";
  if (schema.encoding != "protobuf" || channel.message_encoding != "protobuf") {
    return Error{what + ": not protobuf"};
  }
  pb::FileDescriptorSet set;
  if (schema.data.size() > static_cast<std::size_t>(INT32_MAX) ||
      !set.ParseFromArray(schema.data.data(), static_cast<int>(schema.data.size()))) {
    return Error{what + ": its schema is not a FileDescriptorSet"};
  }
  auto impl = std::make_unique<Impl>();
  impl->pool = std::make_unique<pb::DescriptorPool>();
  std::string why;
  if (!buildSchemaFiles(set, *impl->pool, why)) return Error{what + ": " + why};
  impl->descriptor = impl->pool->FindMessageTypeByName(schema.name);
  if (!impl->descriptor) return Error{what + ": schema has no message '" + schema.name + "'"};
  impl->factory = std::make_unique<pb::DynamicMessageFactory>(impl->pool.get());
  const auto stream = channel.metadata.find("stream");
  const auto columns = channel.metadata.find("columns");
  if (stream == channel.metadata.end() || columns == channel.metadata.end()) {
    return Error{what + ": no stream and columns in its metadata (not written by Periscope)"};
  }
  const auto cols = splitColumns(columns->second);
  if (cols.empty() || cols.size() > kMaxTelemetryColumns || !impl->bindAll(cols)) {
    return Error{what + ": its columns do not match its schema"};
  }
  impl->makeMessage();
  auto out = std::unique_ptr<StreamMessages>(new StreamMessages(std::move(impl)));
  out->stream_ = stream->second;
  out->topic_ = channel.topic;
  out->columns_ = cols;
  return out;
}

}  // namespace periscope::core::mcap
