// core/src/mcap/mcap_parts.h — the MCAP files of one run: `run.mcap`, and with a size limit
// `run-0001.mcap`, `run-0002.mcap` ... Each file is complete on its own (header, every schema
// and channel, /run/config, chunks, summary, footer), so any one of them opens in Foxglove;
// read in order (core/telemetry_log.h) they are the whole run. Also the free-space guard.
//
// Rotation happens before a message that would take the file past `max_file_bytes` once
// finished (McapWriter::projectedFinishedBytes, a worst case), so a file never exceeds the
// limit; the open chunk is closed into the old file first (a chunk never spans files).
// The guard: each time a chunk is closed, the file system's free space is read; below
// `min_free_bytes` the file is finished there (complete, with its summary) and recording stops
// with an error saying so — the room left is for the summary, so the disk never fills.
//
// Threads: one owner (the telemetry writer thread). Errors stick, as McapWriter's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/src/mcap/mcap_writer.h"

namespace periscope::core::mcap {

struct McapPartsOptions {
  int zstd_level = 6;
  std::uint64_t max_file_bytes = 0;  // 0: one file, no limit
  std::uint64_t min_free_bytes = 0;  // 0: no guard
};

// The file name of part `index` (0: run.mcap, 1: run-0001.mcap, ...).
std::string mcapPartName(std::size_t index);

class McapParts {
 public:
  // Creates run.mcap in `directory`; refused if the guard's free space is not there.
  static Result<std::unique_ptr<McapParts>> create(const std::filesystem::path& directory,
                                                   McapPartsOptions options);
  ~McapParts();

  Status addChannel(Schema schema, Channel channel);  // schema.id == channel.schema_id
  Status addMessage(std::uint16_t channel, std::uint64_t log_time,
                    std::span<const std::uint8_t> data);
  // A message every part starts with (the run's configuration), written now as well.
  Status addRepeatedMessage(std::uint16_t channel, std::uint64_t log_time,
                            std::span<const std::uint8_t> data);
  Status closeChunk();
  Status addMetadata(const std::string& name, const StringMap& metadata);
  Status finish();  // the current file; nothing after it

  bool chunkEmpty() const { return writer_->chunkEmpty(); }
  std::uint64_t writtenCount(std::uint16_t channel) const;  // all parts
  std::uint64_t bytesWritten() const { return bytes_before_ + writer_->bytesWritten(); }
  std::size_t partCount() const { return part_index_ + 1; }

 private:
  McapParts(std::filesystem::path directory, McapPartsOptions options)
      : directory_(std::move(directory)), options_(options) {}
  Status openPart();
  Status rotate();
  Status checkFreeSpace();

  std::filesystem::path directory_;
  McapPartsOptions options_;
  std::unique_ptr<McapWriter> writer_;
  std::size_t part_index_ = 0;
  std::vector<std::pair<Schema, Channel>> channels_;
  struct Repeated {
    std::uint16_t channel;
    std::uint64_t log_time;
    Bytes data;
  };
  std::vector<Repeated> repeated_;
  std::map<std::uint16_t, std::uint64_t> written_before_;  // finished parts
  std::uint64_t bytes_before_ = 0;
  bool finished_ = false;
};

}  // namespace periscope::core::mcap
