// core/run_folder.h — where a run's telemetry goes: a fresh runs/<date-time>/ folder per
// run, and the runs/latest link moved to it.
//
// telemetry.directory with "<date-time>" in it becomes the start time (local,
// 2026-12-16_06-01-02; "-2", "-3", ... appended if that folder exists already), so no run
// overwrites another; telemetry.latest_link (a symlink, relative to its own folder) is then
// pointed at the new folder, replaced atomically. A directory without the token is used as it
// is (and the link is left alone): the caller chose that place. A latest_link that is a real
// directory (written by an older Periscope) is never replaced; that is a warning, not an error.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>

#include "core/result.h"
#include "core/telemetry_config.h"

namespace periscope::core {

struct RunFolder {
  std::filesystem::path directory;  // created
  std::filesystem::path link;       // empty: not updated
  std::string warning;              // non-empty: why the link was not updated
  std::string describe() const;     // "runs/2026-12-16_06-01-02 (runs/latest points here)"
};

inline constexpr std::string_view kDateTimeToken = "<date-time>";

// Creates the folder and moves the link. Errors name the folder and the OS reason.
Result<RunFolder> prepareRunFolder(
    const TelemetryConfig& c,
    std::chrono::system_clock::time_point start = std::chrono::system_clock::now());

}  // namespace periscope::core
