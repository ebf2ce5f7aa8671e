// core/src/csv_sink.cpp — CSV files through stdio, with each write's result checked.
#include "core/src/csv_sink.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace periscope::core {

std::string formatCsvRow(std::span<const TelemetryValue> values) {
  std::string out;
  char buf[64];
  for (std::size_t i = 0; i < values.size(); ++i) {
    const TelemetryValue& v = values[i];
    const int n = v.kind == TelemetryValue::Kind::kInt
                      ? std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v.i))
                      : std::snprintf(buf, sizeof buf, "%.9g", v.r);
    if (i > 0) out += ',';
    out.append(buf, static_cast<std::size_t>(n));
  }
  out += '\n';
  return out;
}

namespace {

constexpr TimestampNs kFlushPeriodNs = 1'000'000'000;

class CsvSink final : public TelemetrySink {
 public:
  explicit CsvSink(std::filesystem::path dir) : dir_(std::move(dir)) {}
  ~CsvSink() override {
    for (auto& f : files_) {
      if (f.file) std::fclose(f.file);
    }
  }

  Status addStream(std::size_t index, const std::string& name,
                   const std::vector<std::string>& columns) override {
    const auto path = dir_ / (name + ".csv");
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) {
      return Error{"cannot create telemetry file '" + path.string() + "': " + std::strerror(errno)};
    }
    if (files_.size() <= index) files_.resize(index + 1);
    files_[index].file = f;
    files_[index].path = path;
    std::string header;
    for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
    put(files_[index], header + "\n", 0);
    return {};
  }

  void write(std::size_t index, const TelemetryRow& row) override {
    put(files_[index], formatCsvRow(std::span<const TelemetryValue>(row.values.data(), row.count)),
        1);
  }

  void afterDrain(TimestampNs now_ns) override {
    if (now_ns - last_flush_ns_ < kFlushPeriodNs) return;
    last_flush_ns_ = now_ns;
    flush();
  }

  void flush() override {
    for (auto& f : files_) {
      if (!f.file || !failure_.empty()) continue;
      if (std::fflush(f.file) != 0) return fail(f, "write");
      commit(f);
    }
  }

  void writeRunConfig(const std::string&) override {}  // CSV runs never had it
  void writeMetadata(const std::string&, const std::map<std::string, std::string>&) override {}

  void close(const std::vector<TelemetryStreamStats>& stats) override;

  std::uint64_t written(std::size_t index) const override {
    return index < files_.size() ? files_[index].written : 0;
  }
  std::uint64_t bytesWritten() const override { return bytes_; }
  const std::string& failure() const override { return failure_; }

 private:
  struct File {
    std::FILE* file = nullptr;
    std::filesystem::path path;
    std::uint64_t pending_rows = 0, pending_bytes = 0, written = 0;
  };

  void put(File& f, const std::string& text, std::uint64_t rows) {
    if (!failure_.empty() || !f.file) return;
    if (std::fwrite(text.data(), 1, text.size(), f.file) != text.size()) return fail(f, "write");
    f.pending_rows += rows;
    f.pending_bytes += text.size();
  }
  void commit(File& f) {
    f.written += f.pending_rows;
    bytes_ += f.pending_bytes;
    f.pending_rows = f.pending_bytes = 0;
  }
  void fail(File& f, const char* what) {
    const int err = errno;
    if (failure_.empty()) {
      failure_ = std::string("cannot ") + what + " telemetry file '" + f.path.string() +
                 "': " + std::strerror(err);
    }
  }

  std::filesystem::path dir_;
  std::vector<File> files_;
  std::uint64_t bytes_ = 0;
  TimestampNs last_flush_ns_ = 0;
  std::string failure_;
};

void CsvSink::close(const std::vector<TelemetryStreamStats>& stats) {
  flush();
  for (auto& f : files_) {
    if (f.file && std::fclose(f.file) != 0) fail(f, "close");
    f.file = nullptr;
  }
  File summary;
  summary.path = dir_ / "telemetry_summary.csv";
  summary.file = std::fopen(summary.path.c_str(), "w");
  if (!summary.file) return fail(summary, "create");
  put(summary, "stream,accepted_count,dropped_count,written_count\n", 0);
  for (std::size_t i = 0; i < stats.size(); ++i) {
    put(summary,
        stats[i].name + "," + std::to_string(stats[i].accepted) + "," +
            std::to_string(stats[i].dropped) + "," + std::to_string(written(i)) + "\n",
        0);
  }
  if (std::fclose(summary.file) != 0) fail(summary, "close");
}

}  // namespace

std::unique_ptr<TelemetrySink> makeCsvSink(std::filesystem::path directory) {
  return std::make_unique<CsvSink>(std::move(directory));
}

}  // namespace periscope::core
