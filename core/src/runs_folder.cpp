// core/src/runs_folder.cpp — listing and pruning run folders.
#include "core/runs_folder.h"

#include <algorithm>
#include <array>
#include <fstream>

#include "core/telemetry.h"
#include "core/telemetry_log.h"

namespace periscope::core {
namespace fs = std::filesystem;
namespace {

// An MCAP file ends in its magic once its footer is written (a killed run's does not).
bool endsInMagic(const fs::path& file) {
  static constexpr std::array<char, 8> kMagic{'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  std::ifstream in(file, std::ios::binary);
  in.seekg(-8, std::ios::end);
  std::array<char, 8> tail{};
  return in && in.read(tail.data(), 8) && tail == kMagic;
}

bool isCsvRunFile(const fs::path& f) {
  const auto name = f.filename().string();
  return name == "telemetry_summary.csv" || name == "head_pose.csv" || name == "frames.csv";
}

std::optional<StoredRun> inspect(const fs::path& dir) {
  StoredRun r;
  r.path = dir;
  // Not file_time_type{}: libstdc++'s file clock counts from 2174, so its zero is in the future.
  r.last_written = fs::file_time_type::min();
  std::error_code ec;
  bool csv_run = false;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    r.bytes += e.file_size(ec);
    r.last_written = std::max(r.last_written, e.last_write_time(ec));
    if (e.path().parent_path() != dir) continue;
    if (e.path().extension() == ".csv") ++r.csv_files;
    csv_run = csv_run || isCsvRunFile(e.path());
  }
  const fs::path first = dir / core::kTelemetryMcapFile;
  if (fs::exists(first, ec)) {
    r.complete = true;
    for (const auto& part : core::telemetryMcapParts(first)) {
      ++r.mcap_files;
      r.complete = r.complete && endsInMagic(part);
    }
  } else if (csv_run) {
    r.complete = true;
  } else {
    return std::nullopt;  // not a run
  }
  r.in_use = core::telemetryFolderInUse(dir);
  return r;
}

}  // namespace

core::Result<std::vector<StoredRun>> listRunFolders(const fs::path& runs_dir) {
  std::error_code ec;
  fs::directory_iterator it(runs_dir, ec);
  if (ec)
    return core::Error{"cannot read runs folder '" + runs_dir.string() + "': " + ec.message()};
  std::vector<StoredRun> runs;
  for (const auto& e : it) {
    if (e.is_symlink(ec) || !e.is_directory(ec)) continue;  // runs/latest is a link
    if (auto r = inspect(e.path())) runs.push_back(std::move(*r));
  }
  std::sort(runs.begin(), runs.end(), [](const StoredRun& a, const StoredRun& b) {
    return a.last_written != b.last_written ? a.last_written < b.last_written : a.path < b.path;
  });
  return runs;
}

namespace {

bool selected(const PruneRequest& q, const std::vector<StoredRun>& runs, std::size_t i) {
  if (q.keep) return i + *q.keep < runs.size();  // oldest first: all but the newest N
  if (q.older_than) return runs[i].last_written < q.now - *q.older_than;
  return false;
}

// A link in the runs folder (runs/latest) left pointing at a removed run goes too.
void removeDanglingLinks(const fs::path& runs_dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(runs_dir, ec)) {
    if (e.is_symlink(ec) && !fs::exists(e.path(), ec)) fs::remove(e.path(), ec);
  }
}

}  // namespace

PruneResult pruneRunFolders(const fs::path& runs_dir, const std::vector<StoredRun>& runs,
                            const PruneRequest& request) {
  PruneResult out;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!selected(request, runs, i)) continue;
    const StoredRun& r = runs[i];
    if (r.in_use || core::telemetryFolderInUse(r.path)) {
      out.refused.push_back(r.path.string() + ": being written by a running periscope; kept");
      continue;
    }
    if (!request.dry_run) {
      std::error_code ec;
      fs::remove_all(r.path, ec);
      if (ec) {
        out.refused.push_back(r.path.string() + ": cannot remove: " + ec.message());
        continue;
      }
    }
    out.removed.push_back(r.path);
    out.freed_bytes += r.bytes;
  }
  if (!request.dry_run) removeDanglingLinks(runs_dir);
  return out;
}

core::Result<std::chrono::seconds> parseAge(const std::string& text) {
  const core::Error bad{"'" + text + "' is not an age: a whole number and d, h, m or s (\"30d\")"};
  if (text.size() < 2) return bad;
  const char unit = text.back();
  const std::string number = text.substr(0, text.size() - 1);
  if (number.find_first_not_of("0123456789") != std::string::npos || number.size() > 9) return bad;
  const long long n = std::stoll(number);
  switch (unit) {
    case 'd':
      return std::chrono::seconds(n * 86400);
    case 'h':
      return std::chrono::seconds(n * 3600);
    case 'm':
      return std::chrono::seconds(n * 60);
    case 's':
      return std::chrono::seconds(n);
    default:
      return bad;
  }
}

}  // namespace periscope::core
