// core/src/mcap/chunk_builder.cpp — one chunk's records, compressed with libzstd, and its indexes.
#include "core/src/mcap/chunk_builder.h"

#include <zstd.h>

#include <algorithm>

#include "core/src/mcap/crc32.h"

namespace periscope::core::mcap {

struct ChunkBuilder::Compressor {
  ZSTD_CCtx* ctx = nullptr;
  int level = 0;
  ~Compressor() { ZSTD_freeCCtx(ctx); }
};

ChunkBuilder::ChunkBuilder(int zstd_level) : compressor_(std::make_unique<Compressor>()) {
  compressor_->level = zstd_level;
  if (zstd_level > 0) compressor_->ctx = ZSTD_createCCtx();
}

ChunkBuilder::~ChunkBuilder() = default;

void ChunkBuilder::addMessage(std::uint16_t channel_id, std::uint32_t sequence,
                              std::uint64_t log_time, std::uint64_t publish_time,
                              std::span<const std::uint8_t> data) {
  if (message_count_ == 0) {
    start_time_ = end_time_ = log_time;
  } else {
    start_time_ = std::min(start_time_, log_time);
    end_time_ = std::max(end_time_, log_time);
  }
  ChannelRecords& c = channels_[channel_id];
  const std::size_t before = c.records.size();
  c.index.push_back({log_time, before});
  appendMessage(c.records, channel_id, sequence, log_time, publish_time, data);
  record_bytes_ += c.records.size() - before;
  ++message_count_;
}

std::map<std::uint16_t, std::uint64_t> ChunkBuilder::messageCounts() const {
  std::map<std::uint16_t, std::uint64_t> out;
  for (const auto& [channel, c] : channels_) {
    if (!c.index.empty()) out[channel] = c.index.size();
  }
  return out;
}

Status ChunkBuilder::finish(Bytes& out, std::uint64_t file_offset, ChunkIndex& index) {
  records_.clear();
  for (auto& [channel, c] : channels_) {
    for (auto& e : c.index) e.offset += records_.size();
    records_.insert(records_.end(), c.records.begin(), c.records.end());
  }
  std::span<const std::uint8_t> payload = records_;
  std::string compression;
  if (compressor_->ctx) {
    compressed_.resize(ZSTD_compressBound(records_.size()));
    const std::size_t n =
        ZSTD_compressCCtx(compressor_->ctx, compressed_.data(), compressed_.size(), records_.data(),
                          records_.size(), compressor_->level);
    if (ZSTD_isError(n)) return Error{std::string("zstd: ") + ZSTD_getErrorName(n)};
    payload = std::span<const std::uint8_t>(compressed_.data(), n);
    compression = "zstd";
  }
  const std::size_t chunk_at = out.size();
  appendChunk(out, start_time_, end_time_, records_.size(), crc32(0, records_), compression,
              payload);
  index = {};
  index.message_start_time = start_time_;
  index.message_end_time = end_time_;
  index.chunk_start_offset = file_offset;
  index.chunk_length = out.size() - chunk_at;
  index.compression = compression;
  index.compressed_size = payload.size();
  index.uncompressed_size = records_.size();
  const std::size_t indexes_at = out.size();
  for (auto& [channel, c] : channels_) {
    if (c.index.empty()) continue;
    index.message_index_offsets.emplace_back(channel, file_offset + (out.size() - chunk_at));
    appendMessageIndex(out, channel, c.index);
    c.index.clear();
    c.records.clear();
  }
  index.message_index_length = out.size() - indexes_at;
  records_.clear();
  record_bytes_ = 0;
  message_count_ = 0;
  return {};
}

}  // namespace periscope::core::mcap
