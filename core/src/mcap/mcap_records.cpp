// core/src/mcap/mcap_records.cpp — MCAP record encoding, field by field in specification order.
#include "core/src/mcap/mcap_records.h"

#include <cassert>

namespace periscope::core::mcap {

void putU8(Bytes& out, std::uint8_t v) {
  out.push_back(v);
}
void putU16(Bytes& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU32(Bytes& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU64(Bytes& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putString(Bytes& out, std::string_view s) {
  putU32(out, static_cast<std::uint32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

namespace {

// Opens a record: writes the opcode and a length placeholder; returns where the content starts.
std::size_t begin(Bytes& out, Opcode op) {
  putU8(out, static_cast<std::uint8_t>(op));
  putU64(out, 0);
  return out.size();
}

// Patches the content length of the record whose content starts at `content_start`.
void end(Bytes& out, std::size_t content_start) {
  const std::uint64_t n = out.size() - content_start;
  for (int i = 0; i < 8; ++i) {
    out[content_start - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
  }
}

// Maps and arrays: a uint32 byte length, then the entries.
std::size_t beginSized(Bytes& out) {
  putU32(out, 0);
  return out.size();
}
void endSized(Bytes& out, std::size_t start) {
  const auto n = static_cast<std::uint32_t>(out.size() - start);
  for (int i = 0; i < 4; ++i) {
    out[start - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
  }
}

void putStringMap(Bytes& out, const StringMap& m) {
  const auto at = beginSized(out);
  for (const auto& [k, v] : m) {
    putString(out, k);
    putString(out, v);
  }
  endSized(out, at);
}

}  // namespace

void appendHeader(Bytes& out, std::string_view profile, std::string_view library) {
  const auto at = begin(out, Opcode::kHeader);
  putString(out, profile);
  putString(out, library);
  end(out, at);
}

void appendSchema(Bytes& out, const Schema& s) {
  const auto at = begin(out, Opcode::kSchema);
  putU16(out, s.id);
  putString(out, s.name);
  putString(out, s.encoding);
  putU32(out, static_cast<std::uint32_t>(s.data.size()));
  out.insert(out.end(), s.data.begin(), s.data.end());
  end(out, at);
}

void appendChannel(Bytes& out, const Channel& c) {
  const auto at = begin(out, Opcode::kChannel);
  putU16(out, c.id);
  putU16(out, c.schema_id);
  putString(out, c.topic);
  putString(out, c.message_encoding);
  putStringMap(out, c.metadata);
  end(out, at);
}

void appendMessage(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                   std::uint64_t log_time, std::uint64_t publish_time,
                   std::span<const std::uint8_t> data) {
  const auto at = begin(out, Opcode::kMessage);
  putU16(out, channel_id);
  putU32(out, sequence);
  putU64(out, log_time);
  putU64(out, publish_time);
  out.insert(out.end(), data.begin(), data.end());
  end(out, at);
}

void appendChunk(Bytes& out, std::uint64_t start_time, std::uint64_t end_time,
                 std::uint64_t uncompressed_size, std::uint32_t uncompressed_crc,
                 std::string_view compression, std::span<const std::uint8_t> records) {
  const auto at = begin(out, Opcode::kChunk);
  putU64(out, start_time);
  putU64(out, end_time);
  putU64(out, uncompressed_size);
  putU32(out, uncompressed_crc);
  putString(out, compression);
  putU64(out, records.size());
  out.insert(out.end(), records.begin(), records.end());
  end(out, at);
}

void appendMessageIndex(Bytes& out, std::uint16_t channel_id,
                        std::span<const MessageIndexEntry> entries) {
  const auto at = begin(out, Opcode::kMessageIndex);
  putU16(out, channel_id);
  const auto arr = beginSized(out);
  for (const auto& e : entries) {
    putU64(out, e.log_time);
    putU64(out, e.offset);
  }
  endSized(out, arr);
  end(out, at);
}

void appendChunkIndex(Bytes& out, const ChunkIndex& c) {
  const auto at = begin(out, Opcode::kChunkIndex);
  putU64(out, c.message_start_time);
  putU64(out, c.message_end_time);
  putU64(out, c.chunk_start_offset);
  putU64(out, c.chunk_length);
  const auto map = beginSized(out);
  for (const auto& [channel, offset] : c.message_index_offsets) {
    putU16(out, channel);
    putU64(out, offset);
  }
  endSized(out, map);
  putU64(out, c.message_index_length);
  putString(out, c.compression);
  putU64(out, c.compressed_size);
  putU64(out, c.uncompressed_size);
  end(out, at);
}

void appendStatistics(Bytes& out, const Statistics& s) {
  const auto at = begin(out, Opcode::kStatistics);
  putU64(out, s.message_count);
  putU16(out, s.schema_count);
  putU32(out, s.channel_count);
  putU32(out, s.attachment_count);
  putU32(out, s.metadata_count);
  putU32(out, s.chunk_count);
  putU64(out, s.message_start_time);
  putU64(out, s.message_end_time);
  const auto map = beginSized(out);
  for (const auto& [channel, count] : s.channel_message_counts) {
    putU16(out, channel);
    putU64(out, count);
  }
  endSized(out, map);
  end(out, at);
}

void appendMetadata(Bytes& out, std::string_view name, const StringMap& metadata) {
  const auto at = begin(out, Opcode::kMetadata);
  putString(out, name);
  putStringMap(out, metadata);
  end(out, at);
}

void appendMetadataIndex(Bytes& out, std::uint64_t offset, std::uint64_t length,
                         std::string_view name) {
  const auto at = begin(out, Opcode::kMetadataIndex);
  putU64(out, offset);
  putU64(out, length);
  putString(out, name);
  end(out, at);
}

void appendSummaryOffset(Bytes& out, Opcode group, std::uint64_t start, std::uint64_t length) {
  const auto at = begin(out, Opcode::kSummaryOffset);
  putU8(out, static_cast<std::uint8_t>(group));
  putU64(out, start);
  putU64(out, length);
  end(out, at);
}

void appendDataEnd(Bytes& out, std::uint32_t data_section_crc) {
  const auto at = begin(out, Opcode::kDataEnd);
  putU32(out, data_section_crc);
  end(out, at);
}

void appendFooter(Bytes& out, std::uint64_t summary_start, std::uint64_t summary_offset_start,
                  std::uint32_t summary_crc) {
  const auto at = begin(out, Opcode::kFooter);
  putU64(out, summary_start);
  putU64(out, summary_offset_start);
  putU32(out, summary_crc);
  end(out, at);
  assert(out.size() - at == kFooterContentBytes);
}

}  // namespace periscope::core::mcap
