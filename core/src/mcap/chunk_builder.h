// core/src/mcap/chunk_builder.h — collects message records of one chunk and their message
// indexes, then compresses them (zstd) into a Chunk record followed by its Message Index records.
//
// Inside a chunk the records are grouped by channel (each channel's in the order they came):
// neighbouring records of one stream are alike, so zstd finds far more to share than in the
// streams' interleaving (the MCAP specification sets no order inside a chunk; readers that
// want log-time order sort by the message indexes, stream readers give each topic in order).
//
// Threads: one owner (the telemetry writer thread). Buffers are reused from chunk to chunk.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "core/result.h"
#include "core/src/mcap/mcap_records.h"

namespace periscope::core::mcap {

class ChunkBuilder {
 public:
  // zstd_level 0: records stored uncompressed (compression "").
  explicit ChunkBuilder(int zstd_level);
  ~ChunkBuilder();
  ChunkBuilder(const ChunkBuilder&) = delete;
  ChunkBuilder& operator=(const ChunkBuilder&) = delete;

  void addMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                  std::uint64_t publish_time, std::span<const std::uint8_t> data);

  bool empty() const { return message_count_ == 0; }
  std::size_t uncompressedBytes() const { return record_bytes_; }
  std::uint64_t messageCount() const { return message_count_; }
  // Messages per channel in the open chunk.
  std::map<std::uint16_t, std::uint64_t> messageCounts() const;

  // Appends the Chunk record and its Message Index records to `out`, which will be written at
  // file offset `file_offset`, and fills `index` with their positions. Resets the builder.
  Status finish(Bytes& out, std::uint64_t file_offset, ChunkIndex& index);

 private:
  struct Compressor;
  // One channel's records in the open chunk; offsets in `index` are into `records` until
  // finish() places them.
  struct ChannelRecords {
    Bytes records;
    std::vector<MessageIndexEntry> index;
  };
  std::unique_ptr<Compressor> compressor_;
  std::map<std::uint16_t, ChannelRecords> channels_;  // kept across chunks: buffers reused
  Bytes records_;
  Bytes compressed_;
  std::size_t record_bytes_ = 0;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ = 0, end_time_ = 0;
};

}  // namespace periscope::core::mcap
