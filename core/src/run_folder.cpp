// core/src/run_folder.cpp — one folder per run, and the latest link.
#include "core/run_folder.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace periscope::core {
namespace {

std::string dateTime(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm local{};
  localtime_r(&tt, &local);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d_%H-%M-%S", &local);
  return buf;
}

// Points `link` at `dir` through a temporary link renamed over it, so a reader never finds
// runs/latest missing. Returns a warning, or "" when done.
std::string moveLink(const std::filesystem::path& link, const std::filesystem::path& dir) {
  std::error_code ec;
  const auto st = std::filesystem::symlink_status(link, ec);
  if (std::filesystem::exists(st) && !std::filesystem::is_symlink(st)) {
    return link.string() +
           " is not a symlink (an older Periscope wrote its run there): left as it "
           "is; remove it to have it follow the newest run";
  }
  const std::filesystem::path parent = link.parent_path().empty() ? "." : link.parent_path();
  std::filesystem::create_directories(parent, ec);
  std::filesystem::path target = std::filesystem::relative(dir, parent, ec);
  if (ec || target.empty()) target = std::filesystem::absolute(dir, ec);
  // Appended rather than "." + ...: GCC 12 at -O3 warns -Wrestrict on that (GCC bug 105329).
  std::string tmp_name = ".";
  tmp_name += link.filename().string();
  tmp_name += ".tmp";
  tmp_name += std::to_string(::getpid());
  const std::filesystem::path tmp = parent / tmp_name;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_directory_symlink(target, tmp, ec);
  if (ec) return "cannot create " + tmp.string() + ": " + ec.message();
  if (::rename(tmp.c_str(), link.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(tmp, ec);
    return "cannot point " + link.string() + " at " + dir.string() + ": " + why;
  }
  return {};
}

}  // namespace

std::string RunFolder::describe() const {
  std::string s = directory.string();
  if (!link.empty()) s += " (" + link.string() + " points here)";
  return s;
}

core::Result<RunFolder> prepareRunFolder(const core::TelemetryConfig& c,
                                         std::chrono::system_clock::time_point start) {
  RunFolder f;
  const auto token = c.directory.find(kDateTimeToken);
  std::error_code ec;
  if (token == std::string::npos) {
    f.directory = c.directory;
    std::filesystem::create_directories(f.directory, ec);
    if (ec)
      return core::Error{"cannot create telemetry directory '" + c.directory +
                         "': " + ec.message()};
    return f;
  }
  const std::string stamp = dateTime(start);
  for (int n = 1;; ++n) {
    std::string name = c.directory;
    name.replace(token, kDateTimeToken.size(), n == 1 ? stamp : stamp + "-" + std::to_string(n));
    f.directory = name;
    std::filesystem::create_directories(
        f.directory.parent_path().empty() ? std::filesystem::path(".") : f.directory.parent_path(),
        ec);
    if (ec)
      return core::Error{"cannot create telemetry directory '" +
                         f.directory.parent_path().string() + "': " + ec.message()};
    // create_directory is false (no error) when it exists: another run this second.
    if (std::filesystem::create_directory(f.directory, ec)) break;
    if (ec) {
      return core::Error{"cannot create telemetry directory '" + f.directory.string() +
                         "': " + ec.message()};
    }
    if (n > 100) return core::Error{"cannot find a free folder name for " + f.directory.string()};
  }
  if (!c.latest_link.empty()) {
    f.warning = moveLink(c.latest_link, f.directory);
    if (f.warning.empty()) f.link = c.latest_link;
  }
  return f;
}

}  // namespace periscope::core
