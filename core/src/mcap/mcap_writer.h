// core/src/mcap/mcap_writer.h — writes one MCAP file: header, schemas and channels in the data
// section as they are added, messages in zstd chunks, then Data End, the summary section
// (schemas, channels, statistics, chunk and metadata indexes), summary offsets and the footer.
//
// Crash safety: a chunk reaches the file whole when it is closed (closeChunk, or when it grows
// past chunk_bytes_max), so a killed process loses at most the open chunk; a stream reader
// (or `periscope telemetry repair`) reads everything before it.
//
// Threads: one owner. Errors stick: after the first failed write every call returns it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/src/mcap/chunk_builder.h"
#include "core/src/mcap/mcap_records.h"
#include "core/src/mcap/output_file.h"

namespace periscope::core::mcap {

struct McapWriterOptions {
  int zstd_level = 6;                     // 0: chunks stored uncompressed
  std::size_t chunk_bytes_max = 4 << 20;  // uncompressed; a chunk this big is closed at once
  std::string library = "periscope";      // the Header's library field
};

class McapWriter {
 public:
  static Result<std::unique_ptr<McapWriter>> create(const std::filesystem::path& path,
                                                    McapWriterOptions options = {});
  ~McapWriter();

  // Written at once into the data section (outside any chunk) and kept for the summary.
  Status addSchema(Schema schema);
  Status addChannel(Channel channel);
  // Into the open chunk (its sequence field 0).
  Status addMessage(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                    std::span<const std::uint8_t> data);
  // Writes the open chunk and its message indexes (nothing if empty).
  Status closeChunk();
  Status addMetadata(const std::string& name, const StringMap& metadata);
  // Closes the chunk, writes Data End, summary, summary offsets, footer and magic, closes the
  // file. Call once.
  Status finish();

  std::uint64_t bytesWritten() const { return file_->bytesWritten(); }
  // At most how big the file is once a message of `data_bytes` more is added and the file is
  // finished (open chunk stored as compressed at worst, its indexes, Data End, the summary,
  // `metadata_bytes` more of metadata): what rotation at a size limit checks before each message.
  std::uint64_t projectedFinishedBytes(std::size_t data_bytes, std::size_t metadata_bytes) const;
  bool hasChunks() const { return !chunk_indexes_.empty(); }
  bool chunkEmpty() const { return chunk_.empty(); }
  std::size_t chunkBytes() const { return chunk_.uncompressedBytes(); }
  // Messages of `channel_id` that reached the file (their chunk was written).
  std::uint64_t writtenCount(std::uint16_t channel_id) const;
  int failureErrno() const { return file_->failureErrno(); }

 private:
  McapWriter(std::unique_ptr<OutputFile> file, McapWriterOptions options);
  Status put(const Bytes& bytes);  // writes and keeps the data section CRC
  Bytes summary(std::uint64_t summary_start) const;

  std::unique_ptr<OutputFile> file_;
  McapWriterOptions options_;
  ChunkBuilder chunk_;
  Bytes scratch_;
  std::uint32_t data_crc_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };
  std::vector<MetadataIndex> metadata_indexes_;
  std::uint64_t summary_bytes_ = 0;  // the summary's records so far, but statistics and footer
  std::map<std::uint16_t, std::uint64_t> written_counts_;
  Statistics stats_;
  bool finished_ = false;
};

}  // namespace periscope::core::mcap
