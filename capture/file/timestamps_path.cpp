// capture/file/timestamps_path.cpp — where a recording's timestamps sidecar lives (file_source.h).
#include <system_error>

#include "capture/file_source.h"

namespace periscope::capture {

std::filesystem::path defaultTimestampsPath(const std::filesystem::path& recording) {
  std::error_code ec;
  if (std::filesystem::is_directory(recording, ec)) return recording / "timestamps.csv";
  std::filesystem::path p = recording;
  p += ".timestamps.csv";
  return p;
}

}  // namespace periscope::capture
