// core/src/mcap/telemetry_schemas.h — the telemetry message types of core/proto/, built once
// from the FileDescriptorSet protoc made at build time into a pool of this library's own (not
// protobuf's global generated pool, which every copy of core in a process would fight over).
//
// Threads: any; the pool is built on first use and only read after.
#pragma once

#include <string_view>

#include "core/src/mcap/mcap_records.h"

namespace google::protobuf {
class Descriptor;
class DescriptorPool;
class FileDescriptorSet;
}  // namespace google::protobuf

namespace periscope::core::mcap {

// The message type `full_name` ("foxglove.PoseInFrame", "periscope.telemetry.RobotState"), or
// null if core/proto/ has none by that name.
const google::protobuf::Descriptor* telemetryType(std::string_view full_name);

// Builds every file of `set` into `pool`, imports first whatever their order; false (with the
// reason in `why`) if one does not build. For schemas read from files too: nothing is trusted.
bool buildSchemaFiles(const google::protobuf::FileDescriptorSet& set,
                      google::protobuf::DescriptorPool& pool, std::string& why);

}  // namespace periscope::core::mcap
