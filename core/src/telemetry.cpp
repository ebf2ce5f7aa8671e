// core/telemetry.cpp — the writer thread that drains telemetry queues to CSV files.
#include "core/telemetry.h"

#include <cassert>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/bounded_queue.h"

namespace periscope::core {

struct TelemetryStream::Queue {
  explicit Queue(std::size_t capacity) : rows(capacity) {}
  BoundedQueue<TelemetryRow> rows;
  std::FILE* file = nullptr;  // writer thread only (and set-up before it sees the stream)
  std::uint64_t written = 0;  // writer thread only
};

TelemetryStream::TelemetryStream(std::string name, std::vector<std::string> columns,
                                 std::size_t capacity)
    : name_(std::move(name)),
      columns_(std::move(columns)),
      queue_(std::make_unique<Queue>(capacity)) {}

TelemetryStream::~TelemetryStream() = default;

bool TelemetryStream::push(std::initializer_list<TelemetryValue> values) {
  return push(std::span<const TelemetryValue>(values.begin(), values.size()));
}

bool TelemetryStream::push(std::span<const TelemetryValue> values) {
  assert(values.size() == columns_.size() && "telemetry record has the wrong number of values");
  if (values.size() != columns_.size()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  TelemetryRow row;
  row.count = static_cast<std::uint8_t>(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) row.values[i] = values[i];
  if (!queue_->rows.tryPush(row)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  accepted_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

namespace {

void writeRow(std::FILE* f, const TelemetryRow& row) {
  char buf[64];
  for (std::size_t i = 0; i < row.count; ++i) {
    const TelemetryValue& v = row.values[i];
    int n;
    if (v.kind == TelemetryValue::Kind::kInt) {
      n = std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v.i));
    } else {
      n = std::snprintf(buf, sizeof buf, "%.9g", v.r);
    }
    if (i > 0) std::fputc(',', f);
    std::fwrite(buf, 1, static_cast<std::size_t>(n), f);
  }
  std::fputc('\n', f);
}

}  // namespace

struct TelemetryWriter::Impl {
  TelemetryOptions options;
  mutable std::mutex mutex;  // guards `streams` (set-up) and the drain itself
  std::vector<std::unique_ptr<TelemetryStream>> streams;
  std::condition_variable wake;
  bool stopping = false;
  std::thread thread;

  // Caller holds `mutex`.
  void drainLocked() {
    TelemetryRow row;
    for (auto& s : streams) {
      while (s->queue_->rows.tryPop(row)) {
        writeRow(s->queue_->file, row);
        ++s->queue_->written;
      }
    }
  }

  void run() {
    std::unique_lock lock(mutex);
    while (!stopping) {
      drainLocked();
      wake.wait_for(lock, std::chrono::milliseconds(options.drain_period_ms));
    }
    drainLocked();
  }
};

TelemetryWriter::TelemetryWriter(std::filesystem::path directory, TelemetryOptions options)
    : directory_(std::move(directory)), impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->thread = std::thread([this] { impl_->run(); });
}

Result<std::unique_ptr<TelemetryWriter>> TelemetryWriter::open(
    const std::filesystem::path& directory, TelemetryOptions options) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) {
    return Error{"cannot create telemetry directory '" + directory.string() + "': " + ec.message()};
  }
  if (options.queue_capacity_records < 2 || options.drain_period_ms < 1) {
    return Error{"telemetry options out of range (queue capacity >= 2, drain period >= 1 ms)"};
  }
  return std::unique_ptr<TelemetryWriter>(new TelemetryWriter(directory, options));
}

TelemetryWriter::~TelemetryWriter() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  impl_->thread.join();
  const auto summary_path = directory_ / "telemetry_summary.csv";
  std::FILE* summary = std::fopen(summary_path.c_str(), "w");
  if (summary) std::fputs("stream,accepted_count,dropped_count,written_count\n", summary);
  for (auto& s : impl_->streams) {
    std::fclose(s->queue_->file);
    if (summary) {
      std::fprintf(summary, "%s,%llu,%llu,%llu\n", s->name().c_str(),
                   static_cast<unsigned long long>(s->accepted()),
                   static_cast<unsigned long long>(s->dropped()),
                   static_cast<unsigned long long>(s->queue_->written));
    }
  }
  if (summary) std::fclose(summary);
}

Result<TelemetryStream*> TelemetryWriter::addStream(std::string_view name,
                                                    std::span<const std::string_view> columns) {
  if (columns.empty() || columns.size() > kMaxTelemetryColumns) {
    return Error{"telemetry stream '" + std::string(name) + "' needs 1 to " +
                 std::to_string(kMaxTelemetryColumns) + " columns"};
  }
  std::vector<std::string> cols(columns.begin(), columns.end());
  std::lock_guard lock(impl_->mutex);
  for (auto& s : impl_->streams) {
    if (s->name() == name) {
      if (s->columns_ == cols) return s.get();
      return Error{"telemetry stream '" + std::string(name) +
                   "' is already registered with other columns"};
    }
  }
  const auto path = directory_ / (std::string(name) + ".csv");
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    return Error{"cannot create telemetry file '" + path.string() + "': " + std::strerror(errno)};
  }
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i > 0) std::fputc(',', f);
    std::fputs(cols[i].c_str(), f);
  }
  std::fputc('\n', f);
  auto stream = std::unique_ptr<TelemetryStream>(new TelemetryStream(
      std::string(name), std::move(cols), impl_->options.queue_capacity_records));
  stream->queue_->file = f;
  impl_->streams.push_back(std::move(stream));
  return impl_->streams.back().get();
}

void TelemetryWriter::flush() {
  std::lock_guard lock(impl_->mutex);
  impl_->drainLocked();
  for (auto& s : impl_->streams) std::fflush(s->queue_->file);
}

std::vector<TelemetryStreamStats> TelemetryWriter::stats() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<TelemetryStreamStats> out;
  for (auto& s : impl_->streams) {
    out.push_back({s->name(), s->accepted(), s->dropped(), s->queue_->written});
  }
  return out;
}

}  // namespace periscope::core

#include "core/telemetry_config.h"

namespace periscope::core {

void bindTelemetryConfig(ConfigBinder& b, TelemetryConfig& c) {
  b.value("enabled", c.enabled, "Write per-stream CSV telemetry (frames.csv, robot.csv, ...)");
  b.value("directory", c.directory,
          "Directory for the CSV files of a run; created if missing. <date-time> becomes the "
          "run's start time (2026-12-16_06-01-02), so each run has its own folder");
  b.value("latest_link", c.latest_link,
          "Symlink pointed at the newest run's folder when the directory has <date-time>; empty: "
          "none");
  b.value("queue_capacity_records", c.queue_capacity_records, {16, 1 << 22},
          "Records buffered per stream before new ones are dropped (and counted)");
  b.value("drain_period_ms", c.drain_period_ms, {1, 1000},
          "How often the writer thread moves records to disk, milliseconds");
}

}  // namespace periscope::core
