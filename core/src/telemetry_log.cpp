// core/src/telemetry_log.cpp — run.mcap back into per-stream tables, and out to CSV files.
#include "core/telemetry_log.h"

#include <cstdio>
#include <memory>

#include "core/src/csv_sink.h"
#include "core/src/mcap/mcap_parts.h"
#include "core/src/mcap/mcap_reader.h"
#include "core/src/mcap/telemetry_messages.h"

namespace periscope::core {

const TelemetryTable* TelemetryLog::table(std::string_view stream) const {
  for (const auto& t : tables) {
    if (t.stream == stream) return &t;
  }
  return nullptr;
}

namespace {

// Per channel: its decoder and table, made when the channel is first needed.
struct Decoders {
  TelemetryLog& log;
  struct Entry {
    std::unique_ptr<mcap::StreamMessages> messages;
    std::size_t table = 0;
  };
  std::map<std::uint16_t, Entry> by_channel;
  std::map<std::uint16_t, bool> unusable;  // /tf and other channels that are not a stream
  std::map<std::uint16_t, std::uint64_t> undecodable;
  std::vector<TelemetryValue> row;

  Entry* entry(const mcap::Schema* schema, const mcap::Channel& c) {
    if (auto it = by_channel.find(c.id); it != by_channel.end()) return &it->second;
    if (unusable.count(c.id)) return nullptr;
    if (!schema || !c.metadata.count("stream")) {
      unusable[c.id] = true;
      return nullptr;
    }
    auto d = mcap::StreamMessages::fromChannel(*schema, c);
    if (!d) {
      unusable[c.id] = true;
      log.problems.push_back(d.error().message + ": skipped");
      return nullptr;
    }
    log.tables.push_back({(*d)->stream(), (*d)->topic(), (*d)->columns(), {}});
    return &by_channel.emplace(c.id, Entry{std::move(*d), log.tables.size() - 1}).first->second;
  }

  void message(const mcap::Schema* schema, const mcap::Channel& c, const mcap::ScannedMessage& m) {
    if (c.topic == "/run/config") return runConfig(schema, c, m);
    Entry* e = entry(schema, c);
    if (!e) return;
    if (!e->messages->decode(m.data, m.log_time, row)) {
      ++undecodable[c.id];
      return;
    }
    log.tables[e->table].rows.push_back(row);
  }

  // /run/config through the same reflection as the streams: its one string column.
  void runConfig(const mcap::Schema* schema, const mcap::Channel& c,
                 const mcap::ScannedMessage& m) {
    if (!schema) return;
    mcap::Channel as_stream = c;
    as_stream.metadata = {{"stream", "run_config"}, {"columns", "time_ns"}};
    auto d = mcap::StreamMessages::fromChannel(*schema, as_stream);
    if (d) log.run_config_toml = (*d)->decodeString(m.data, "toml");
  }

  // Streams with no message still get their (empty) table; tables in channel order, which is
  // the order the run registered its streams.
  void finish(const mcap::ScanReport& report) {
    for (const auto& [id, c] : report.channels) {
      const auto s = report.schemas.find(c.schema_id);
      (void)entry(s == report.schemas.end() ? nullptr : &s->second, c);
    }
    std::vector<TelemetryTable> ordered;
    for (auto& [id, e] : by_channel) {
      ordered.push_back(std::move(log.tables[e.table]));
      e.table = ordered.size() - 1;
    }
    log.tables = std::move(ordered);
  }
};

}  // namespace

std::vector<std::filesystem::path> telemetryMcapParts(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool folder = fs::is_directory(path, ec);
  if (!folder && path.filename() != kTelemetryMcapFile) return {path};
  const fs::path dir = folder ? path : path.parent_path();
  std::vector<fs::path> parts{dir / kTelemetryMcapFile};
  for (std::size_t i = 1;; ++i) {
    const fs::path next = dir / mcap::mcapPartName(i);
    if (!fs::exists(next, ec)) break;
    parts.push_back(next);
  }
  return parts;
}

Result<TelemetryLog> readTelemetryMcap(const std::filesystem::path& path) {
  TelemetryLog log;
  log.complete = true;
  Decoders d{log, {}, {}, {}, {}};
  const auto parts = telemetryMcapParts(path);
  for (const auto& file : parts) {
    auto scanned =
        mcap::scanMcap(file, [&](const mcap::Schema* schema, const mcap::Channel& c,
                                 const mcap::ScannedMessage& m) { d.message(schema, c, m); });
    if (!scanned) return scanned.error();
    d.finish(*scanned);
    log.complete = log.complete && scanned->complete;
    const std::string where = parts.size() > 1 ? file.filename().string() + ": " : "";
    for (auto& p : scanned->problems) log.problems.push_back(where + p);
    // Later parts' metadata wins: the last file holds the run's final telemetry_summary.
    for (auto& [name, values] : scanned->metadata) {
      log.metadata[name] = std::map<std::string, std::string>(values.begin(), values.end());
    }
  }
  for (const auto& [channel, n] : d.undecodable) {
    log.problems.push_back(std::to_string(n) + " messages on channel " + std::to_string(channel) +
                           " did not decode: skipped");
  }
  return log;
}

namespace {

Status writeText(const std::filesystem::path& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{"cannot create '" + path.string() + "'"};
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if ((std::fclose(f) != 0) || !ok) return Error{"cannot write '" + path.string() + "'"};
  return {};
}

}  // namespace

Status exportTelemetryCsv(const TelemetryLog& log, const std::filesystem::path& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) return Error{"cannot create '" + directory.string() + "': " + ec.message()};
  for (const auto& t : log.tables) {
    std::string text;
    for (std::size_t i = 0; i < t.columns.size(); ++i) text += (i ? "," : "") + t.columns[i];
    text += '\n';
    for (const auto& row : t.rows) text += formatCsvRow(row);
    if (auto st = writeText(directory / (t.stream + ".csv"), text); !st) return st;
  }
  const auto summary = log.metadata.find("telemetry_summary");
  if (summary == log.metadata.end()) return {};
  std::string text = "stream,accepted_count,dropped_count,written_count\n";
  for (const auto& t : log.tables) {
    auto get = [&](const char* what) {
      const auto it = summary->second.find(t.stream + "." + what);
      return it == summary->second.end() ? std::string() : it->second;  // not known
    };
    text += t.stream + "," + get("accepted_count") + "," + get("dropped_count") + "," +
            get("written_count") + "\n";
  }
  return writeText(directory / "telemetry_summary.csv", text);
}

}  // namespace periscope::core
