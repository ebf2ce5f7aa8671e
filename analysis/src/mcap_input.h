// analysis/src/mcap_input.h — a run recorded as run.mcap, given to the CSV stream readers: each
// run.mcap among the inputs (the file, or a run folder holding one) is exported into a temporary
// folder of the CSV files telemetry.format = "csv" writes, so both formats take one code path
// and give the same figures.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/result.h"

namespace periscope::analysis {

class McapInputs {
 public:
  // Exports every run.mcap among `inputs`; the others are passed through as they are.
  static core::Result<McapInputs> exportAll(std::span<const std::filesystem::path> inputs);
  ~McapInputs();  // removes the temporary folders
  McapInputs(McapInputs&& other) noexcept;
  McapInputs(const McapInputs&) = delete;

  const std::vector<std::filesystem::path>& inputs() const { return inputs_; }
  const std::vector<std::string>& notes() const { return notes_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // A source path as the user knows it: an exported CSV named after its run.mcap and topic.
  std::string sourceName(const std::string& path) const;
  // `text` with every exported file's path given as sourceName gives it.
  std::string rewritePaths(std::string text) const;

 private:
  McapInputs() = default;
  std::vector<std::filesystem::path> inputs_;
  std::vector<std::string> notes_, warnings_;
  struct Export {
    std::filesystem::path mcap, folder;
  };
  std::vector<Export> exports_;
};

}  // namespace periscope::analysis
