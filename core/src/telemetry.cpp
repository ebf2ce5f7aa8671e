// core/telemetry.cpp — the writer thread that drains telemetry queues into a sink (MCAP or CSV).
#include "core/telemetry.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/bounded_queue.h"
#include "core/clock.h"
#include "core/src/csv_sink.h"
#include "core/src/mcap/mcap_sink.h"
#include "core/src/telemetry_sink.h"

namespace periscope::core {

struct TelemetryStream::Queue {
  explicit Queue(std::size_t capacity) : rows(capacity) {}
  BoundedQueue<TelemetryRow> rows;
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

// The run folder's flock, held while its writer lives: `periscope runs prune` leaves a folder
// alone while someone holds it (released by the kernel however the process ends).
struct FolderLock {
  int fd = -1;
  ~FolderLock() {
    if (fd >= 0) ::close(fd);
  }
  Status acquire(const std::filesystem::path& directory) {
    fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
      return Error{"cannot open telemetry directory '" + directory.string() +
                   "': " + std::strerror(errno)};
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      return Error{"telemetry directory '" + directory.string() +
                   "' is being written by another run"};
    }
    return {};
  }
};

bool telemetryFolderInUse(const std::filesystem::path& directory) {
  FolderLock probe;  // taken and given back at once
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return false;
  probe.fd = fd;
  return ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
}

struct TelemetryWriter::Impl {
  TelemetryOptions options;
  FolderLock lock;
  std::unique_ptr<TelemetrySink> sink;
  mutable std::mutex mutex;  // guards `streams` (set-up), the sink and the drain itself
  std::vector<std::unique_ptr<TelemetryStream>> streams;
  std::condition_variable wake;
  bool stopping = false;
  std::thread thread;
  std::atomic<bool> failed{false};
  std::string failure;  // set once, before `failed`

  // Caller holds `mutex`.
  void drainLocked() {
    TelemetryRow row;
    for (std::size_t i = 0; i < streams.size(); ++i) {
      while (streams[i]->queue_->rows.tryPop(row)) sink->write(i, row);
    }
    sink->afterDrain(Clock::nowNs());
    noteFailureLocked();
  }

  // The first failure is said once, on the terminal; the HUD reads recordingFailure().
  void noteFailureLocked() {
    if (failed.load(std::memory_order_relaxed) || sink->failure().empty()) return;
    failure = "telemetry recording stopped: " + sink->failure() + " (the run goes on)";
    failed.store(true, std::memory_order_release);
    spdlog::error("{}", failure);
  }

  void run() {
    std::unique_lock lock(mutex);
    while (!stopping) {
      drainLocked();
      wake.wait_for(lock, std::chrono::milliseconds(options.drain_period_ms));
    }
    drainLocked();
  }

  std::vector<TelemetryStreamStats> statsLocked() const {
    std::vector<TelemetryStreamStats> out;
    for (std::size_t i = 0; i < streams.size(); ++i) {
      const auto& s = streams[i];
      out.push_back({s->name(), s->accepted(), s->dropped(), sink->written(i)});
    }
    return out;
  }
};

TelemetryWriter::TelemetryWriter(std::filesystem::path directory, TelemetryOptions options)
    : directory_(std::move(directory)), impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}

Result<std::unique_ptr<TelemetryWriter>> TelemetryWriter::open(
    const std::filesystem::path& directory, TelemetryOptions options) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) {
    return Error{"cannot create telemetry directory '" + directory.string() + "': " + ec.message()};
  }
  if (options.queue_capacity_records < 2 || options.drain_period_ms < 1 ||
      options.chunk_period_ms < 1 || options.zstd_level < 0 || options.zstd_level > 19 ||
      options.foxglove_rate_hz < 0 ||
      (options.max_run_bytes > 0 && options.max_run_bytes < kMinRunBytes)) {
    return Error{
        "telemetry options out of range (queue capacity >= 2, drain period >= 1 ms, "
        "chunk period >= 1 ms, zstd level 0..19, Foxglove rate >= 0 Hz, a file size limit of 0 "
        "or at least 1 MB)"};
  }
  auto w = std::unique_ptr<TelemetryWriter>(new TelemetryWriter(directory, options));
  if (auto st = w->impl_->lock.acquire(directory); !st) return st.error();
  if (options.format == TelemetryFormat::kCsv) {
    w->impl_->sink = makeCsvSink(directory);
  } else {
    mcap::McapSinkOptions m;
    m.chunk_period_ns = static_cast<TimestampNs>(options.chunk_period_ms) * 1'000'000;
    m.zstd_level = options.zstd_level;
    m.transform_period_ns =
        options.foxglove_rate_hz > 0 ? 1'000'000'000 / options.foxglove_rate_hz : 0;
    m.max_file_bytes = options.max_run_bytes;
    m.min_free_bytes = options.min_free_bytes;
    auto sink = mcap::makeMcapSink(directory, m);
    if (!sink) return sink.error();
    w->impl_->sink = std::move(*sink);
  }
  w->impl_->thread = std::thread([impl = w->impl_.get()] { impl->run(); });
  return w;
}

TelemetryWriter::~TelemetryWriter() {
  if (!impl_->thread.joinable()) return;  // open() failed before the writer started
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  impl_->thread.join();
  impl_->sink->close(impl_->statsLocked());
  impl_->noteFailureLocked();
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
  if (auto st = impl_->sink->addStream(impl_->streams.size(), std::string(name), cols); !st) {
    return st.error();
  }
  auto stream = std::unique_ptr<TelemetryStream>(new TelemetryStream(
      std::string(name), std::move(cols), impl_->options.queue_capacity_records));
  impl_->streams.push_back(std::move(stream));
  return impl_->streams.back().get();
}

void TelemetryWriter::flush() {
  std::lock_guard lock(impl_->mutex);
  impl_->drainLocked();
  impl_->sink->flush();
  impl_->noteFailureLocked();
}

void TelemetryWriter::writeRunConfig(const std::string& toml) {
  std::lock_guard lock(impl_->mutex);
  impl_->sink->writeRunConfig(toml);
}

void TelemetryWriter::writeMetadata(const std::string& name,
                                    const std::map<std::string, std::string>& values) {
  std::lock_guard lock(impl_->mutex);
  impl_->sink->writeMetadata(name, values);
}

std::vector<TelemetryStreamStats> TelemetryWriter::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->statsLocked();
}

std::uint64_t TelemetryWriter::bytesWritten() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->sink->bytesWritten();
}

std::string TelemetryWriter::recordingFailure() const {
  if (!impl_->failed.load(std::memory_order_acquire)) return {};
  return impl_->failure;
}

}  // namespace periscope::core

#include "core/telemetry_config.h"

namespace periscope::core {

void validate(const TelemetryConfig& c, ConfigErrors& errors) {
  errors.require(c.max_run_bytes == 0 || c.max_run_bytes >= static_cast<std::int64_t>(kMinRunBytes),
                 "telemetry.max_run_bytes",
                 std::to_string(c.max_run_bytes) + " is too small: 0 (no limit) or at least " +
                     std::to_string(kMinRunBytes) + " (a file holds its schemas and a chunk)");
}

void bindTelemetryConfig(ConfigBinder& b, TelemetryConfig& c) {
  b.value("enabled", c.enabled, "Record the run's telemetry (run.mcap; docs/telemetry.md)");
  b.choice("format", c.format, {"mcap", "csv"},
           "mcap: one run.mcap (protobuf messages, zstd chunks; opens in Foxglove and "
           "PlotJuggler). csv: one CSV file per stream (deprecated, removed after this release; "
           "`periscope export RUN --csv` makes the same files from a run.mcap)");
  b.value("directory", c.directory,
          "Directory for the files of a run; created if missing. <date-time> becomes the "
          "run's start time (2026-12-16_06-01-02), so each run has its own folder");
  b.value("latest_link", c.latest_link,
          "Symlink pointed at the newest run's folder when the directory has <date-time>; empty: "
          "none");
  b.value("queue_capacity_records", c.queue_capacity_records, {16, 1 << 22},
          "Records buffered per stream before new ones are dropped (and counted)");
  b.value("drain_period_ms", c.drain_period_ms, {1, 1000},
          "How often the writer thread moves records to disk, milliseconds");
  b.value("max_run_bytes", c.max_run_bytes, {0, std::int64_t{1} << 50},
          "run.mcap: the largest a file may grow, bytes; past it the run goes on in "
          "run-0001.mcap, run-0002.mcap ..., each complete and indexed (0: no limit; else at "
          "least 1 MB)");
  b.value("min_free_bytes", c.min_free_bytes, {0, std::int64_t{1} << 50},
          "run.mcap: recording stops (the file finished, complete) when the file system has "
          "less free space than this, bytes; a run that would start below it is refused (0: no "
          "guard)");
  b.value("foxglove_rate_hz", c.foxglove_rate_hz, {0, 1000},
          "run.mcap: the head and camera poses as Foxglove's /tf and /3d/* topics (for its 3D "
          "panel) at this rate; every sample stays on /head/pose and /robot/state. 0: none");
}

}  // namespace periscope::core
