// core/src/mcap/mcap_reader.h — reads an MCAP file front to back, record by record, without
// trusting it: every length is checked against the file's size and a cap before anything is
// read, decompressed or allocated, so a cut-off or hostile file gives what is readable and a
// list of what was not, never a crash. Needs no summary (a crashed run has none).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/result.h"
#include "core/src/mcap/mcap_records.h"

namespace periscope::core::mcap {

struct ReadLimits {
  std::uint64_t max_record_bytes = 64ull << 20;              // one record's content
  std::uint64_t max_chunk_uncompressed_bytes = 64ull << 20;  // one chunk, decompressed
};

struct ScannedMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::span<const std::uint8_t> data;  // valid during the callback only
};

struct ScanReport {
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<std::pair<std::string, StringMap>> metadata;
  std::uint64_t message_count = 0;
  std::uint64_t chunk_count = 0;
  bool complete = false;  // Data End, footer and closing magic all found
  // The data section's readable part ends here: after its last whole record.
  std::uint64_t data_end_offset = 0;
  // Where each readable chunk is, with the message index records found after it.
  std::vector<ChunkIndex> chunk_indexes;
  Statistics statistics;              // counted from the messages read
  std::vector<std::string> problems;  // each skipped part, and why reading stopped early
};

// Called for every message whose channel is known, in file order; `schema` is null when the
// channel's schema is not in the file.
using MessageFn = std::function<void(const Schema* schema, const Channel&, const ScannedMessage&)>;

// Errors only when the file cannot be opened or is not MCAP at all (no leading magic); damage
// after that goes into ScanReport::problems.
Result<ScanReport> scanMcap(const std::filesystem::path& path, const MessageFn& on_message,
                            ReadLimits limits = {});

}  // namespace periscope::core::mcap
