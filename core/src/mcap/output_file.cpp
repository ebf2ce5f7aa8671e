// core/src/mcap/output_file.cpp — write(2) in a loop; ENOSPC and EFBIG named for the operator.
#include "core/src/mcap/output_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace periscope::core::mcap {

namespace {

// What the operator can do about the common causes, not only strerror's words.
std::string describe(int err) {
  if (err == ENOSPC) return "the disk is full (ENOSPC)";
  if (err == EFBIG)
    return "the file reached the size limit for this process or file system (EFBIG)";
  if (err == EDQUOT) return "the disk quota is used up (EDQUOT)";
  return std::strerror(err);
}

}  // namespace

Result<std::unique_ptr<OutputFile>> OutputFile::create(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return Error{"cannot create telemetry file '" + path.string() + "': " + describe(errno)};
  }
  // Past RLIMIT_FSIZE the kernel sends SIGXFSZ, whose default action ends the process: the run
  // must go on, so take EFBIG from write(2) instead.
  ::signal(SIGXFSZ, SIG_IGN);
  return std::unique_ptr<OutputFile>(new OutputFile(path, fd));
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
}

Status OutputFile::fail(int err, const char* what) {
  if (failure_errno_ == 0) {
    failure_errno_ = err;
    failure_ = std::string("cannot ") + what + " telemetry file '" + path_.string() +
               "': " + describe(err);
  }
  return Error{failure_};
}

Status OutputFile::write(std::span<const std::uint8_t> bytes) {
  if (failure_errno_ != 0) return Error{failure_};
  if (fd_ < 0) return fail(EBADF, "write");
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(errno, "write");
    }
    if (n == 0) return fail(EIO, "write");
    bytes_written_ += static_cast<std::uint64_t>(n);
    bytes = bytes.subspan(static_cast<std::size_t>(n));
  }
  return {};
}

Status OutputFile::close() {
  if (fd_ < 0) return failure_errno_ ? Status(Error{failure_}) : Status();
  const int fd = fd_;
  fd_ = -1;
  // close(2) may report a deferred write error (NFS, quotas): it counts like a write failure.
  if (::close(fd) != 0) return fail(errno, "close");
  return failure_errno_ ? Status(Error{failure_}) : Status();
}

}  // namespace periscope::core::mcap
