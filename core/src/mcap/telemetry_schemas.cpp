// core/src/mcap/telemetry_schemas.cpp — the embedded FileDescriptorSet, made a DescriptorPool.
#include "core/src/mcap/telemetry_schemas.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <memory>
#include <string>
#include <vector>

namespace periscope::core::mcap {

extern const unsigned char kTelemetrySchemasData[];
extern const std::size_t kTelemetrySchemasSize;

namespace pb = google::protobuf;

namespace {

class FirstError : public pb::DescriptorPool::ErrorCollector {
 public:
  void AddError(const std::string&, const std::string&, const pb::Message*, ErrorLocation,
                const std::string& message) override {
    if (first.empty()) first = message;
  }
  std::string first;
};

const pb::DescriptorPool& pool() {
  static const std::unique_ptr<pb::DescriptorPool> p = [] {
    auto built = std::make_unique<pb::DescriptorPool>();
    pb::FileDescriptorSet set;
    std::string why;
    // Built from our own build's bytes: a failure is a build error, and leaves the pool empty
    // (every stream then gets a message type made from its columns).
    if (set.ParseFromArray(kTelemetrySchemasData, static_cast<int>(kTelemetrySchemasSize))) {
      (void)buildSchemaFiles(set, *built, why);
    }
    return built;
  }();
  return *p;
}

}  // namespace

const pb::Descriptor* telemetryType(std::string_view full_name) {
  return pool().FindMessageTypeByName(std::string(full_name));
}

bool buildSchemaFiles(const pb::FileDescriptorSet& set, pb::DescriptorPool& pool,
                      std::string& why) {
  std::vector<bool> built(static_cast<std::size_t>(set.file_size()), false);
  for (int pass = 0; pass <= set.file_size(); ++pass) {
    bool progress = false;
    for (int i = 0; i < set.file_size(); ++i) {
      const auto& f = set.file(i);
      if (built[static_cast<std::size_t>(i)]) continue;
      bool ready = true;
      for (const auto& dep : f.dependency()) ready = ready && pool.FindFileByName(dep) != nullptr;
      if (!ready) continue;
      FirstError errors;
      if (!pool.BuildFileCollectingErrors(f, &errors)) {
        why = "schema file '" + f.name() + "': " + errors.first;
        return false;
      }
      built[static_cast<std::size_t>(i)] = progress = true;
    }
    if (!progress) break;
  }
  return true;
}

}  // namespace periscope::core::mcap
