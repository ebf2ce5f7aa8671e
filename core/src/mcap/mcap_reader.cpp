// core/src/mcap/mcap_reader.cpp — the front-to-back scan: record prefix, bounds, dispatch.
#include "core/src/mcap/mcap_reader.h"

#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "core/src/mcap/byte_cursor.h"
#include "core/src/mcap/crc32.h"

namespace periscope::core::mcap {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

bool readAt(std::FILE* f, std::uint64_t offset, std::span<std::uint8_t> out) {
  if (std::fseek(f, static_cast<long>(offset), SEEK_SET) != 0) return false;
  return std::fread(out.data(), 1, out.size(), f) == out.size();
}

bool parseSchema(ByteCursor c, Schema& s) {
  std::span<const std::uint8_t> data;
  if (!c.u16(s.id) || !c.string(s.name) || !c.string(s.encoding) || !c.prefixed(data)) {
    return false;
  }
  s.data.assign(data.begin(), data.end());
  return s.id != 0;  // the specification: schema id 0 is invalid
}

bool parseStringMap(ByteCursor& c, StringMap& m) {
  std::span<const std::uint8_t> bytes;
  if (!c.prefixed(bytes)) return false;
  ByteCursor e(bytes);
  while (e.left() > 0) {
    std::string k, v;
    if (!e.string(k) || !e.string(v)) return false;
    m[std::move(k)] = std::move(v);
  }
  return true;
}

bool parseChannel(ByteCursor c, Channel& ch) {
  return c.u16(ch.id) && c.u16(ch.schema_id) && c.string(ch.topic) &&
         c.string(ch.message_encoding) && parseStringMap(c, ch.metadata);
}

bool parseMessage(ByteCursor c, ScannedMessage& m) {
  if (!c.u16(m.channel_id) || !c.u32(m.sequence) || !c.u64(m.log_time) || !c.u64(m.publish_time)) {
    return false;
  }
  m.data = c.rest();
  return true;
}

struct Scan {
  const MessageFn& on_message;
  const ReadLimits& limits;
  ScanReport report;
  std::vector<std::uint8_t> decompressed;

  void problem(std::uint64_t at, const std::string& what) {
    report.problems.push_back("byte " + std::to_string(at) + ": " + what);
  }

  void message(const ScannedMessage& m) {
    const auto it = report.channels.find(m.channel_id);
    if (it == report.channels.end()) return;  // counted by the caller's problem
    auto& st = report.statistics;
    st.message_start_time =
        st.message_count ? std::min(st.message_start_time, m.log_time) : m.log_time;
    st.message_end_time = std::max(st.message_end_time, m.log_time);
    ++st.message_count;
    ++st.channel_message_counts[m.channel_id];
    ++report.message_count;
    const auto schema = report.schemas.find(it->second.schema_id);
    if (on_message) {
      on_message(schema == report.schemas.end() ? nullptr : &schema->second, it->second, m);
    }
  }

  // Schema, Channel and Message: the records that may stand inside or outside a chunk.
  bool common(std::uint8_t op, std::span<const std::uint8_t> content, std::uint64_t at) {
    if (op == static_cast<std::uint8_t>(Opcode::kSchema)) {
      Schema s;
      if (!parseSchema(ByteCursor(content), s))
        problem(at, "unreadable schema record skipped");
      else
        report.schemas.try_emplace(s.id, std::move(s));
    } else if (op == static_cast<std::uint8_t>(Opcode::kChannel)) {
      Channel c;
      if (!parseChannel(ByteCursor(content), c))
        problem(at, "unreadable channel record skipped");
      else
        report.channels.try_emplace(c.id, std::move(c));
    } else if (op == static_cast<std::uint8_t>(Opcode::kMessage)) {
      ScannedMessage m;
      if (!parseMessage(ByteCursor(content), m)) {
        problem(at, "unreadable message record skipped");
      } else if (!report.channels.count(m.channel_id)) {
        problem(at, "message on unknown channel " + std::to_string(m.channel_id) + " skipped");
      } else {
        message(m);
      }
    } else {
      return false;
    }
    return true;
  }

  std::span<const std::uint8_t> decompress(const std::string& compression,
                                           std::span<const std::uint8_t> records,
                                           std::uint64_t uncompressed_size, std::uint64_t at) {
    if (uncompressed_size > limits.max_chunk_uncompressed_bytes) {
      problem(at, "chunk claims " + std::to_string(uncompressed_size) +
                      " bytes uncompressed, over the reader's limit: skipped");
      return {};
    }
    if (compression.empty()) {
      if (records.size() != uncompressed_size) problem(at, "chunk size mismatch: skipped");
      return records.size() == uncompressed_size ? records : std::span<const std::uint8_t>{};
    }
    if (compression != "zstd") {
      problem(at, "chunk compression '" + compression + "' not supported: skipped");
      return {};
    }
    decompressed.resize(uncompressed_size);
    const std::size_t n =
        ZSTD_decompress(decompressed.data(), decompressed.size(), records.data(), records.size());
    if (ZSTD_isError(n) || n != uncompressed_size) {
      problem(at, "chunk does not decompress to its stated size: skipped");
      return {};
    }
    return decompressed;
  }

  bool chunk(std::span<const std::uint8_t> content, std::uint64_t at, std::uint64_t record_bytes) {
    ByteCursor c(content);
    ChunkIndex idx;
    std::uint32_t crc = 0;
    std::uint64_t records_size = 0;
    std::span<const std::uint8_t> records;
    if (!c.u64(idx.message_start_time) || !c.u64(idx.message_end_time) ||
        !c.u64(idx.uncompressed_size) || !c.u32(crc) || !c.string(idx.compression) ||
        !c.u64(records_size) || records_size > c.left() || !c.bytes(records_size, records)) {
      problem(at, "unreadable chunk header: chunk skipped");
      return false;
    }
    const auto plain = decompress(idx.compression, records, idx.uncompressed_size, at);
    if (plain.size() != idx.uncompressed_size) return false;
    if (crc != 0 && crc32(0, plain) != crc) {
      problem(at, "chunk CRC mismatch: chunk skipped");
      return false;
    }
    innerRecords(plain, at);
    idx.chunk_start_offset = at;
    idx.chunk_length = record_bytes;
    idx.compressed_size = records_size;
    report.chunk_indexes.push_back(std::move(idx));
    ++report.chunk_count;
    return true;
  }

  void innerRecords(std::span<const std::uint8_t> plain, std::uint64_t chunk_at) {
    ByteCursor c(plain);
    while (c.left() > 0) {
      std::uint8_t op = 0;
      std::uint64_t len = 0;
      std::span<const std::uint8_t> content;
      if (!c.u8(op) || !c.u64(len) || len > c.left() || !c.bytes(len, content)) {
        problem(chunk_at, "a record inside the chunk runs past its end: rest of chunk skipped");
        return;
      }
      common(op, content, chunk_at);
    }
  }
};

}  // namespace

Result<ScanReport> scanMcap(const std::filesystem::path& path, const MessageFn& on_message,
                            ReadLimits limits) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) return Error{"cannot open '" + path.string() + "'"};
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  std::uint8_t magic[8] = {};
  if (ec || size < 8 || !readAt(f.get(), 0, magic) || !std::equal(magic, magic + 8, kMagic)) {
    return Error{"'" + path.string() + "' is not an MCAP file (no MCAP magic at its start)"};
  }
  Scan scan{on_message, limits, {}, {}};
  ScanReport& r = scan.report;
  r.data_end_offset = 8;
  std::uint64_t pos = 8;
  std::vector<std::uint8_t> record;
  bool follows_chunk = false;  // the previous record was a readable chunk or its index
  while (true) {
    std::uint8_t prefix[kRecordPrefixBytes];
    if (pos == size) {
      scan.problem(pos, "the file ends without Data End and summary (cut off: a crash?)");
      break;
    }
    if (size - pos < kRecordPrefixBytes || !readAt(f.get(), pos, prefix)) {
      scan.problem(pos, "the file ends inside a record (cut off)");
      break;
    }
    ByteCursor pc(prefix);
    std::uint8_t op = 0;
    std::uint64_t len = 0;
    (void)pc.u8(op);
    (void)pc.u64(len);
    if (len > size - pos - kRecordPrefixBytes) {
      scan.problem(pos, "a record of " + std::to_string(len) +
                            " bytes runs past the end of the file (cut off)");
      break;
    }
    if (len > limits.max_record_bytes) {
      scan.problem(pos, "a record of " + std::to_string(len) + " bytes is over the reader's limit");
      break;
    }
    record.resize(len);
    if (!readAt(f.get(), pos + kRecordPrefixBytes, record)) {
      scan.problem(pos, "read error");
      break;
    }
    const std::uint64_t record_bytes = kRecordPrefixBytes + len;
    const bool after_chunk = follows_chunk;
    follows_chunk = false;
    if (op == static_cast<std::uint8_t>(Opcode::kDataEnd) ||
        op == static_cast<std::uint8_t>(Opcode::kFooter)) {
      std::uint8_t tail[8] = {};
      r.complete = op == static_cast<std::uint8_t>(Opcode::kDataEnd) && size >= 16 &&
                   readAt(f.get(), size - 8, tail) && std::equal(tail, tail + 8, kMagic);
      if (!r.complete) scan.problem(pos, "the summary or the closing magic is missing");
      break;
    }
    if (op == static_cast<std::uint8_t>(Opcode::kChunk)) {
      follows_chunk = scan.chunk(record, pos, record_bytes);
    } else if (op == static_cast<std::uint8_t>(Opcode::kMessageIndex)) {
      std::uint16_t channel = 0;
      follows_chunk = after_chunk;  // a chunk's message indexes follow it, one per channel
      if (after_chunk && ByteCursor(record).u16(channel)) {
        auto& last = r.chunk_indexes.back();
        last.message_index_offsets.emplace_back(channel, pos);
        last.message_index_length += record_bytes;
      }
    } else if (op == static_cast<std::uint8_t>(Opcode::kMetadata)) {
      ByteCursor c(record);
      std::string name;
      StringMap m;
      if (c.string(name) && parseStringMap(c, m)) {
        r.metadata.emplace_back(std::move(name), std::move(m));
      } else {
        scan.problem(pos, "unreadable metadata record skipped");
      }
    } else {
      scan.common(op, record, pos);  // Header and unknown (private) records are passed over
    }
    pos += record_bytes;
    r.data_end_offset = pos;
  }
  return r;
}

}  // namespace periscope::core::mcap
