// core/src/mcap/mcap_records.h — MCAP records as bytes (the MCAP specification, mcap.dev/spec):
// little-endian fixed-width fields, uint32-prefixed strings and maps, one function per record.
//
// Each append* adds one whole record (opcode, uint64 content length, content) to `out`.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace periscope::core::mcap {

using Bytes = std::vector<std::uint8_t>;

// The 8 bytes an MCAP file starts and ends with.
inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// opcode (1) + content length (8)
inline constexpr std::size_t kRecordPrefixBytes = 9;
// Message content before its data: channel id, sequence, log time, publish time.
inline constexpr std::size_t kMessageHeaderBytes = 2 + 4 + 8 + 8;
// Footer content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::size_t kFooterContentBytes = 8 + 8 + 4;

using StringMap = std::map<std::string, std::string>;

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding;
  Bytes data;
};

struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  StringMap metadata;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::uint64_t chunk_start_offset = 0, chunk_length = 0;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct MessageIndexEntry {
  std::uint64_t log_time = 0, offset = 0;  // offset into the chunk's uncompressed records
};

// Little-endian primitives, appended.
void putU8(Bytes& out, std::uint8_t v);
void putU16(Bytes& out, std::uint16_t v);
void putU32(Bytes& out, std::uint32_t v);
void putU64(Bytes& out, std::uint64_t v);
void putString(Bytes& out, std::string_view s);

void appendHeader(Bytes& out, std::string_view profile, std::string_view library);
void appendSchema(Bytes& out, const Schema& s);
void appendChannel(Bytes& out, const Channel& c);
void appendMessage(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                   std::uint64_t log_time, std::uint64_t publish_time,
                   std::span<const std::uint8_t> data);
void appendChunk(Bytes& out, std::uint64_t start_time, std::uint64_t end_time,
                 std::uint64_t uncompressed_size, std::uint32_t uncompressed_crc,
                 std::string_view compression, std::span<const std::uint8_t> records);
void appendMessageIndex(Bytes& out, std::uint16_t channel_id,
                        std::span<const MessageIndexEntry> entries);
void appendChunkIndex(Bytes& out, const ChunkIndex& c);
void appendStatistics(Bytes& out, const Statistics& s);
void appendMetadata(Bytes& out, std::string_view name, const StringMap& metadata);
void appendMetadataIndex(Bytes& out, std::uint64_t offset, std::uint64_t length,
                         std::string_view name);
void appendSummaryOffset(Bytes& out, Opcode group, std::uint64_t start, std::uint64_t length);
void appendDataEnd(Bytes& out, std::uint32_t data_section_crc);
// The summary CRC covers the footer's own opcode, length and two offsets as well: a writer
// appends the footer with summary_crc 0, computes the CRC and patches the last 4 bytes.
void appendFooter(Bytes& out, std::uint64_t summary_start, std::uint64_t summary_offset_start,
                  std::uint32_t summary_crc);

}  // namespace periscope::core::mcap
