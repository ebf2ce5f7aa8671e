// core/src/mcap/output_file.h — an append-only file whose every write and close is checked:
// bytes are counted as write(2) reports them on the file, and the first failure sticks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "core/result.h"

namespace periscope::core::mcap {

class OutputFile {
 public:
  // Creates (truncates) `path`. The error names the file and the OS reason.
  static Result<std::unique_ptr<OutputFile>> create(const std::filesystem::path& path);
  ~OutputFile();  // closes if close() was not called (its result is then lost)
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Writes all of `bytes` (retrying short writes and EINTR). After a failure every call fails
  // with the same error and nothing more is written.
  Status write(std::span<const std::uint8_t> bytes);
  Status close();

  std::uint64_t bytesWritten() const { return bytes_written_; }
  // errno of the first failure (ENOSPC, EFBIG, ...), 0 if none.
  int failureErrno() const { return failure_errno_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  OutputFile(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  Status fail(int err, const char* what);
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t bytes_written_ = 0;
  int failure_errno_ = 0;
  std::string failure_;
};

}  // namespace periscope::core::mcap
