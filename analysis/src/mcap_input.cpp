// analysis/src/mcap_input.cpp — run.mcap inputs exported to temporary CSV folders.
#include "analysis/src/mcap_input.h"

#include <unistd.h>

#include <optional>

#include "core/telemetry.h"
#include "core/telemetry_log.h"

namespace periscope::analysis {
namespace fs = std::filesystem;

namespace {

// The run.mcap an input names, if it names one.
std::optional<fs::path> mcapOf(const fs::path& input) {
  std::error_code ec;
  if (fs::is_directory(input, ec)) {
    const fs::path f = input / core::kTelemetryMcapFile;
    if (fs::is_regular_file(f, ec)) return f;
    return std::nullopt;
  }
  if (input.extension() == ".mcap") return input;
  return std::nullopt;
}

}  // namespace

core::Result<McapInputs> McapInputs::exportAll(std::span<const fs::path> inputs) {
  McapInputs out;
  for (const fs::path& input : inputs) {
    const auto mcap = mcapOf(input);
    if (!mcap) {
      out.inputs_.push_back(input);
      continue;
    }
    auto log = core::readTelemetryMcap(*mcap);
    if (!log) return log.error();
    if (!log->complete) {
      out.warnings_.push_back(mcap->string() +
                              " has no summary (the run was killed?): read up to its last whole "
                              "chunk; `periscope telemetry repair` gives it one");
    }
    for (const auto& p : log->problems) out.warnings_.push_back(mcap->string() + ": " + p);
    const fs::path folder =
        fs::temp_directory_path() / ("periscope-analyze-" + std::to_string(::getpid()) + "-" +
                                     std::to_string(out.exports_.size()));
    std::error_code ec;
    fs::remove_all(folder, ec);
    out.exports_.push_back({*mcap, folder});
    if (auto st = core::exportTelemetryCsv(*log, folder); !st) return st.error();
    out.inputs_.push_back(folder);
  }
  return out;
}

McapInputs::McapInputs(McapInputs&& other) noexcept
    : inputs_(std::move(other.inputs_)),
      notes_(std::move(other.notes_)),
      warnings_(std::move(other.warnings_)),
      exports_(std::move(other.exports_)) {
  other.exports_.clear();
}

McapInputs::~McapInputs() {
  for (const auto& e : exports_) {
    std::error_code ec;
    fs::remove_all(e.folder, ec);
  }
}

std::string McapInputs::sourceName(const std::string& path) const {
  for (const auto& e : exports_) {
    const std::string folder = e.folder.string() + "/";
    if (path.rfind(folder, 0) == 0)
      return e.mcap.string() + " (" + path.substr(folder.size()) + ")";
  }
  return path;
}

std::string McapInputs::rewritePaths(std::string text) const {
  for (const auto& e : exports_) {
    const std::string folder = e.folder.string() + "/";
    for (std::size_t at; (at = text.find(folder)) != std::string::npos;) {
      text.replace(at, folder.size(), e.mcap.string() + ": ");
    }
  }
  return text;
}

}  // namespace periscope::analysis
