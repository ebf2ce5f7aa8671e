// core/src/mcap/mcap_writer.cpp — the MCAP file layout, record by record.
#include "core/src/mcap/mcap_writer.h"

#include <algorithm>

#include "core/src/mcap/crc32.h"

namespace periscope::core::mcap {

McapWriter::McapWriter(std::unique_ptr<OutputFile> file, McapWriterOptions options)
    : file_(std::move(file)), options_(std::move(options)), chunk_(options_.zstd_level) {}

McapWriter::~McapWriter() = default;

Result<std::unique_ptr<McapWriter>> McapWriter::create(const std::filesystem::path& path,
                                                       McapWriterOptions options) {
  auto file = OutputFile::create(path);
  if (!file) return file.error();
  auto w = std::unique_ptr<McapWriter>(new McapWriter(std::move(*file), std::move(options)));
  Bytes start(std::begin(kMagic), std::end(kMagic));
  // No well-known profile fits (those are ROS's): the empty profile, protobuf messages.
  appendHeader(start, "", w->options_.library);
  if (auto st = w->put(start); !st) return st.error();
  return w;
}

Status McapWriter::put(const Bytes& bytes) {
  if (auto st = file_->write(bytes); !st) return st;
  data_crc_ = crc32(data_crc_, bytes);
  return {};
}

Status McapWriter::addSchema(Schema schema) {
  scratch_.clear();
  appendSchema(scratch_, schema);
  if (auto st = put(scratch_); !st) return st;
  summary_bytes_ += scratch_.size();
  schemas_.push_back(std::move(schema));
  return {};
}

Status McapWriter::addChannel(Channel channel) {
  scratch_.clear();
  appendChannel(scratch_, channel);
  if (auto st = put(scratch_); !st) return st;
  summary_bytes_ += scratch_.size();
  channels_.push_back(std::move(channel));
  return {};
}

Status McapWriter::addMessage(std::uint16_t channel_id, std::uint64_t log_time,
                              std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  if (file_->failureErrno() != 0) return file_->write({});
  // Sequence 0 ("not relevant", as the specification allows): this writer never leaves a gap
  // in what it was given (drops happen before it and are counted in the telemetry summary),
  // and a counter would cost about 3 compressed bytes a message.
  chunk_.addMessage(channel_id, 0, log_time, publish_time, data);
  if (chunk_.uncompressedBytes() >= options_.chunk_bytes_max) return closeChunk();
  return {};
}

Status McapWriter::closeChunk() {
  if (chunk_.empty()) return file_->failureErrno() ? file_->write({}) : Status();
  const std::map<std::uint16_t, std::uint64_t> counts = chunk_.messageCounts();
  const std::uint64_t messages = chunk_.messageCount();
  scratch_.clear();
  ChunkIndex index;
  if (auto st = chunk_.finish(scratch_, file_->bytesWritten(), index); !st) return st;
  if (auto st = put(scratch_); !st) return st;
  // Counted only now: these messages are on the file.
  for (const auto& [channel, n] : counts) {
    written_counts_[channel] += n;
    stats_.channel_message_counts[channel] += n;
  }
  if (stats_.message_count == 0) {
    stats_.message_start_time = index.message_start_time;
    stats_.message_end_time = index.message_end_time;
  } else {
    stats_.message_start_time = std::min(stats_.message_start_time, index.message_start_time);
    stats_.message_end_time = std::max(stats_.message_end_time, index.message_end_time);
  }
  stats_.message_count += messages;
  Bytes entry;
  appendChunkIndex(entry, index);
  summary_bytes_ += entry.size();
  chunk_indexes_.push_back(std::move(index));
  return {};
}

Status McapWriter::addMetadata(const std::string& name, const StringMap& metadata) {
  // Metadata is not allowed inside a chunk; write the open chunk first so the order in the
  // file matches the order of events.
  if (auto st = closeChunk(); !st) return st;
  scratch_.clear();
  appendMetadata(scratch_, name, metadata);
  const std::uint64_t offset = file_->bytesWritten();
  if (auto st = put(scratch_); !st) return st;
  metadata_indexes_.push_back({offset, scratch_.size(), name});
  Bytes entry;
  appendMetadataIndex(entry, offset, scratch_.size(), name);
  summary_bytes_ += entry.size();
  return {};
}

std::uint64_t McapWriter::projectedFinishedBytes(std::size_t data_bytes,
                                                 std::size_t metadata_bytes) const {
  const std::size_t record = kRecordPrefixBytes + 2 + 4 + 8 + 8 + data_bytes;
  const std::size_t chunk_records = chunk_.uncompressedBytes() + record;
  const std::uint64_t messages = chunk_.messageCount() + 1;
  const std::uint64_t channels = channels_.size();
  // Chunk record (its fields, the compression name) and zstd's worst case.
  const std::uint64_t chunk =
      kRecordPrefixBytes + 8 * 4 + 4 + 4 + 4 + chunk_records + chunk_records / 128 + 512;
  const std::uint64_t indexes = messages * 16 + channels * (kRecordPrefixBytes + 2 + 4);
  const std::uint64_t chunk_index = 128 + channels * 10;
  // Data End, statistics (with a count per channel), summary offsets, footer, magic.
  const std::uint64_t closing = 13 + 64 + channels * 10 + 6 * 26 + 29 + 8;
  const std::uint64_t metadata = metadata_bytes ? metadata_bytes + 64 : 0;
  return file_->bytesWritten() + chunk + indexes + summary_bytes_ + chunk_index + closing +
         metadata;
}

std::uint64_t McapWriter::writtenCount(std::uint16_t channel_id) const {
  const auto it = written_counts_.find(channel_id);
  return it == written_counts_.end() ? 0 : it->second;
}

Bytes McapWriter::summary(std::uint64_t summary_start) const {
  Bytes out;
  std::vector<std::tuple<Opcode, std::uint64_t, std::uint64_t>> groups;
  auto group = [&](Opcode op, auto&& append_all) {
    const std::size_t at = out.size();
    append_all();
    if (out.size() > at) groups.emplace_back(op, summary_start + at, out.size() - at);
  };
  group(Opcode::kSchema, [&] {
    for (const auto& s : schemas_) appendSchema(out, s);
  });
  group(Opcode::kChannel, [&] {
    for (const auto& c : channels_) appendChannel(out, c);
  });
  Statistics stats = stats_;
  stats.schema_count = static_cast<std::uint16_t>(schemas_.size());
  stats.channel_count = static_cast<std::uint32_t>(channels_.size());
  stats.metadata_count = static_cast<std::uint32_t>(metadata_indexes_.size());
  stats.chunk_count = static_cast<std::uint32_t>(chunk_indexes_.size());
  group(Opcode::kStatistics, [&] { appendStatistics(out, stats); });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& c : chunk_indexes_) appendChunkIndex(out, c);
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const auto& m : metadata_indexes_) appendMetadataIndex(out, m.offset, m.length, m.name);
  });
  const std::uint64_t offsets_start = summary_start + out.size();
  for (const auto& [op, start, length] : groups) appendSummaryOffset(out, op, start, length);
  appendFooter(out, summary_start, offsets_start, 0);
  // The summary CRC runs from the summary's start through the footer's summary_offset_start.
  const std::uint32_t crc = crc32(0, std::span<const std::uint8_t>(out.data(), out.size() - 4));
  for (int i = 0; i < 4; ++i) {
    out[out.size() - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  out.insert(out.end(), std::begin(kMagic), std::end(kMagic));
  return out;
}

Status McapWriter::finish() {
  if (finished_) return Error{"MCAP writer finished twice"};
  finished_ = true;
  if (auto st = closeChunk(); !st) {
    (void)file_->close();
    return st;
  }
  scratch_.clear();
  appendDataEnd(scratch_, data_crc_);
  if (auto st = file_->write(scratch_); !st) {
    (void)file_->close();
    return st;
  }
  if (auto st = file_->write(summary(file_->bytesWritten())); !st) {
    (void)file_->close();
    return st;
  }
  return file_->close();
}

}  // namespace periscope::core::mcap
