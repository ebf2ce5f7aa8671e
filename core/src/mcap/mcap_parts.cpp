// core/src/mcap/mcap_parts.cpp — rotation of a run's MCAP files and the free-space guard.
#include "core/src/mcap/mcap_parts.h"

#include <spdlog/spdlog.h>
#include <sys/statvfs.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace periscope::core::mcap {
namespace {

// Headroom for the telemetry summary metadata written at the end (about 60 bytes a stream).
constexpr std::size_t kClosingMetadataBytes = 4096;

}  // namespace

std::string mcapPartName(std::size_t index) {
  if (index == 0) return "run.mcap";
  char buf[32];
  std::snprintf(buf, sizeof buf, "run-%04zu.mcap", index);
  return buf;
}

McapParts::~McapParts() = default;

Result<std::unique_ptr<McapParts>> McapParts::create(const std::filesystem::path& directory,
                                                     McapPartsOptions options) {
  auto p = std::unique_ptr<McapParts>(new McapParts(directory, options));
  if (auto st = p->checkFreeSpace(); !st) return st.error();
  if (auto st = p->openPart(); !st) return st.error();
  return p;
}

Status McapParts::checkFreeSpace() {
  if (options_.min_free_bytes == 0) return {};
  struct statvfs fs {};
  if (::statvfs(directory_.c_str(), &fs) != 0) {
    return Error{"cannot read the free space of '" + directory_.string() +
                 "': " + std::strerror(errno)};
  }
  const std::uint64_t free_bytes = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
  if (free_bytes >= options_.min_free_bytes) return {};
  return Error{"only " + std::to_string(free_bytes) + " bytes free on '" + directory_.string() +
               "' (telemetry.min_free_bytes = " + std::to_string(options_.min_free_bytes) +
               "): stopped before the disk is full"};
}

Status McapParts::openPart() {
  McapWriterOptions w;
  w.zstd_level = options_.zstd_level;
  auto writer = McapWriter::create(directory_ / mcapPartName(part_index_), w);
  if (!writer) return writer.error();
  writer_ = std::move(*writer);
  for (const auto& [schema, channel] : channels_) {
    if (auto st = writer_->addSchema(schema); !st) return st;
    if (auto st = writer_->addChannel(channel); !st) return st;
  }
  for (const auto& r : repeated_) {
    if (auto st = writer_->addMessage(r.channel, r.log_time, r.log_time, r.data); !st) return st;
  }
  return {};
}

Status McapParts::addChannel(Schema schema, Channel channel) {
  if (auto st = writer_->addSchema(schema); !st) return st;
  if (auto st = writer_->addChannel(channel); !st) return st;
  channels_.emplace_back(std::move(schema), std::move(channel));
  return {};
}

// The old part is finished whole (its last chunk, a telemetry_part note naming the next file,
// its summary); the next one starts with every channel and the repeated messages.
Status McapParts::rotate() {
  if (auto st = writer_->closeChunk(); !st) return st;
  StringMap note{{"part_index", std::to_string(part_index_)},
                 {"next_file", mcapPartName(part_index_ + 1)}};
  if (auto st = writer_->addMetadata("telemetry_part", note); !st) return st;
  if (auto st = writer_->finish(); !st) return st;
  for (const auto& [schema, channel] : channels_) {
    written_before_[channel.id] += writer_->writtenCount(channel.id);
  }
  bytes_before_ += writer_->bytesWritten();
  ++part_index_;
  // Once per file of max_file_bytes: the writer thread may log.
  spdlog::info("telemetry: {} reached telemetry.max_run_bytes; the run goes on in {}",
               mcapPartName(part_index_ - 1), mcapPartName(part_index_));
  Status st = checkFreeSpace();
  if (st) st = openPart();
  if (!st) finished_ = true;  // the old part is complete; the new one has nothing to add
  return st;
}

Status McapParts::addMessage(std::uint16_t channel, std::uint64_t log_time,
                             std::span<const std::uint8_t> data) {
  if (finished_) return Error{"telemetry file finished"};
  if (options_.max_file_bytes > 0 && writer_->hasChunks() &&
      writer_->projectedFinishedBytes(data.size(), kClosingMetadataBytes) >
          options_.max_file_bytes) {
    if (auto st = rotate(); !st) return st;
  } else if (options_.max_file_bytes > 0 && !writer_->chunkEmpty() &&
             writer_->projectedFinishedBytes(data.size(), kClosingMetadataBytes) >
                 options_.max_file_bytes) {
    // The first chunk of a part: closed early so that the part stays under the limit.
    if (auto st = closeChunk(); !st) return st;
    return addMessage(channel, log_time, data);
  }
  return writer_->addMessage(channel, log_time, log_time, data);
}

Status McapParts::addRepeatedMessage(std::uint16_t channel, std::uint64_t log_time,
                                     std::span<const std::uint8_t> data) {
  repeated_.push_back({channel, log_time, Bytes(data.begin(), data.end())});
  return addMessage(channel, log_time, data);
}

Status McapParts::closeChunk() {
  if (finished_) return {};
  if (auto st = writer_->closeChunk(); !st) return st;
  if (auto st = checkFreeSpace(); !st) {
    (void)finish();  // complete, with its summary, while there is room for it
    return st;
  }
  return {};
}

Status McapParts::addMetadata(const std::string& name, const StringMap& metadata) {
  if (finished_) return {};
  return writer_->addMetadata(name, metadata);
}

Status McapParts::finish() {
  if (finished_) return {};
  finished_ = true;
  return writer_->finish();
}

std::uint64_t McapParts::writtenCount(std::uint16_t channel) const {
  const auto it = written_before_.find(channel);
  return (it == written_before_.end() ? 0 : it->second) + writer_->writtenCount(channel);
}

}  // namespace periscope::core::mcap
