// core/src/mcap/mcap_sizes.cpp — a run.mcap's bytes per topic (`periscope telemetry sizes`),
// to see which stream the file's size comes from.
#include <zstd.h>

#include <map>

#include "core/src/mcap/mcap_reader.h"
#include "core/src/mcap/mcap_records.h"
#include "core/telemetry_log.h"

namespace periscope::core {
namespace {

constexpr std::uint64_t kWindowNs = 1'000'000'000;
constexpr std::uint64_t kIndexEntryBytes = 16;              // log time, offset
constexpr std::uint64_t kIndexRecordBytes = 1 + 8 + 2 + 4;  // opcode, length, channel, array
constexpr std::uint64_t kMessageRecordPrefix = 1 + 8 + 2 + 4 + 8 + 8;  // through publish_time

// One topic's records, compressed a window at a time.
struct TopicWindows {
  TelemetryTopicSize size;
  mcap::Bytes window;
  std::uint64_t window_start = 0;
  bool open = false;

  void compress(int level) {
    if (window.empty()) return;
    mcap::Bytes out(ZSTD_compressBound(window.size()));
    const std::size_t n =
        ZSTD_compress(out.data(), out.size(), window.data(), window.size(), level);
    size.compressed_bytes += ZSTD_isError(n) ? window.size() : n;
    size.index_bytes += kIndexRecordBytes;
    window.clear();
  }

  void add(const mcap::ScannedMessage& m, int level) {
    if (!open || m.log_time / kWindowNs != window_start) {
      compress(level);
      window_start = m.log_time / kWindowNs;
      open = true;
    }
    mcap::appendMessage(window, m.channel_id, m.sequence, m.log_time, m.publish_time, m.data);
    ++size.messages;
    size.record_bytes += kMessageRecordPrefix + m.data.size();
    size.index_bytes += kIndexEntryBytes;
  }
};

}  // namespace

Result<TelemetrySizes> measureTelemetryMcap(const std::filesystem::path& file, int zstd_level) {
  std::map<std::uint16_t, TopicWindows> topics;
  auto scanned = mcap::scanMcap(
      file, [&](const mcap::Schema*, const mcap::Channel& c, const mcap::ScannedMessage& m) {
        auto& t = topics[c.id];
        t.size.topic = c.topic;
        t.add(m, zstd_level);
      });
  if (!scanned) return scanned.error();
  TelemetrySizes out;
  std::error_code ec;
  out.file_bytes = std::filesystem::file_size(file, ec);
  for (const auto& ci : scanned->chunk_indexes) {
    out.chunk_bytes += ci.chunk_length;
    out.message_index_bytes += ci.message_index_length;
  }
  for (const auto& [id, c] : scanned->channels) {
    auto& t = topics[id];
    t.compress(zstd_level);
    t.size.topic = c.topic;
    out.topics.push_back(t.size);
  }
  return out;
}

}  // namespace periscope::core
