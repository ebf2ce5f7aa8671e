// core/src/mcap/mcap_repair.cpp — `periscope telemetry repair`: a killed run's run.mcap (no
// summary, maybe a cut-off chunk) rewritten whole from what a front-to-back read recovers, into
// a new file that then replaces it: indexes are built fresh, so none can be half there.
#include <cstdio>
#include <filesystem>
#include <set>

#include "core/src/mcap/mcap_reader.h"
#include "core/src/mcap/mcap_writer.h"
#include "core/telemetry_log.h"

namespace periscope::core {
namespace {

// Copies each message into `w`, adding its schema and channel before their first message.
struct Copier {
  mcap::McapWriter& w;
  std::set<std::uint16_t> schemas, channels;
  Status status;

  void message(const mcap::Schema* schema, const mcap::Channel& c, const mcap::ScannedMessage& m) {
    if (!status) return;
    if (schema && schemas.insert(schema->id).second) status = w.addSchema(*schema);
    mcap::Channel channel = c;
    if (!schema) channel.schema_id = 0;
    if (status && channels.insert(c.id).second) status = w.addChannel(channel);
    if (status) status = w.addMessage(c.id, m.log_time, m.publish_time, m.data);
  }
};

// A killed run never wrote its summary: the rows that reached the file are counted from it;
// how many were accepted or dropped is not known, so those keys are absent.
mcap::StringMap recoveredSummary(const mcap::ScanReport& scan) {
  mcap::StringMap m{{"recovered_by_repair", "true"}};
  for (const auto& [id, c] : scan.channels) {
    const auto stream = c.metadata.find("stream");
    if (stream == c.metadata.end()) continue;
    const auto n = scan.statistics.channel_message_counts.find(id);
    m[stream->second + ".written_count"] =
        std::to_string(n == scan.statistics.channel_message_counts.end() ? 0 : n->second);
  }
  return m;
}

}  // namespace

Result<TelemetryRepair> repairTelemetryMcap(const std::filesystem::path& file) {
  auto check = mcap::scanMcap(file, nullptr);
  if (!check) return check.error();
  TelemetryRepair r;
  r.was_complete = check->complete;
  r.problems = check->problems;
  if (check->complete) return r;
  const auto temp = std::filesystem::path(file).concat(".repairing");
  mcap::McapWriterOptions options;
  options.chunk_bytes_max = 1 << 20;
  auto w = mcap::McapWriter::create(temp, options);
  if (!w) return w.error();
  Copier copy{**w, {}, {}, {}};
  auto scan = mcap::scanMcap(file, [&](const mcap::Schema* s, const mcap::Channel& c,
                                       const mcap::ScannedMessage& m) { copy.message(s, c, m); });
  Status st = copy.status;
  if (scan && st) {
    bool has_summary = false;
    for (const auto& [name, values] : scan->metadata) {
      has_summary = has_summary || name == "telemetry_summary";
      if (st) st = (*w)->addMetadata(name, values);
    }
    if (st && !has_summary) st = (*w)->addMetadata("telemetry_summary", recoveredSummary(*scan));
  }
  if (st) st = (*w)->finish();
  if (!scan || !st) {
    std::remove(temp.c_str());
    return scan ? st.error() : scan.error();
  }
  r.messages = scan->message_count;
  r.chunks = scan->chunk_count;
  r.kept_bytes = scan->data_end_offset;
  std::error_code ec;
  r.dropped_bytes = std::filesystem::file_size(file, ec) - scan->data_end_offset;
  std::filesystem::rename(temp, file, ec);
  if (ec) return Error{"cannot replace '" + file.string() + "': " + ec.message()};
  return r;
}

}  // namespace periscope::core
