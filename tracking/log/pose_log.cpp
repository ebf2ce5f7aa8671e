// tracking/log/pose_log.cpp — pose log parsing (Periscope CSV and thesis format), sampling.
#include "tracking/pose_log.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/telemetry_log.h"

namespace periscope::tracking {
namespace {

std::vector<std::string_view> splitFields(std::string_view line, bool csv) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  auto isSep = [csv](char c) { return csv ? c == ',' : (c == ' ' || c == '\t' || c == '_'); };
  while (i <= line.size()) {
    if (!csv) {
      while (i < line.size() && isSep(line[i])) ++i;
      if (i == line.size()) break;
    }
    std::size_t j = i;
    while (j < line.size() && !isSep(line[j])) ++j;
    std::string_view f = line.substr(i, j - i);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    out.push_back(f);
    i = j + 1;
  }
  return out;
}

bool toDouble(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

std::string where(std::string_view what, std::size_t line_no) {
  return std::string(what) + " line " + std::to_string(line_no);
}

}  // namespace

core::Result<PoseLog> parsePoseLog(std::string_view text, std::string_view what,
                                   double max_norm_error) {
  PoseLog log;
  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(start, end - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back(l);
    start = end + 1;
  }
  std::size_t first = 0;
  while (first < lines.size() && lines[first].find_first_not_of(" \t") == std::string_view::npos)
    ++first;
  if (first == lines.size()) return core::Error{std::string(what) + ": no pose samples"};

  // Periscope CSV if the first line names time_ns; otherwise the thesis format.
  const bool csv = lines[first].find("time_ns") != std::string_view::npos;
  std::array<int, 8> col{0, 1, 2, 3, 4, 5, 6, 7};  // t x y z qw qx qy qz
  std::size_t min_fields = 8;
  if (csv) {
    const auto names = splitFields(lines[first], true);
    constexpr std::array<std::string_view, 8> kNames{"time_ns", "x_mm", "y_mm", "z_mm",
                                                     "qw",      "qx",   "qy",   "qz"};
    min_fields = 0;
    for (std::size_t k = 0; k < kNames.size(); ++k) {
      const auto it = std::find(names.begin(), names.end(), kNames[k]);
      if (it == names.end()) {
        return core::Error{where(what, first + 1) + ": header has no column '" +
                           std::string(kNames[k]) + "'"};
      }
      col[k] = static_cast<int>(it - names.begin());
      min_fields = std::max(min_fields, static_cast<std::size_t>(col[k]) + 1);
    }
    ++first;
  }
  for (std::size_t n = first; n < lines.size(); ++n) {
    if (lines[n].find_first_not_of(" \t") == std::string_view::npos) continue;
    if (!csv && lines[n].front() == '#') continue;
    const auto f = splitFields(lines[n], csv);
    if (f.size() < min_fields) {
      return core::Error{where(what, n + 1) + ": expected " + std::to_string(min_fields) +
                         " fields, found " + std::to_string(f.size())};
    }
    std::array<double, 8> v{};
    for (std::size_t k = 0; k < 8; ++k) {
      if (!toDouble(f[static_cast<std::size_t>(col[k])], v[k])) {
        return core::Error{where(what, n + 1) + ": field " + std::to_string(col[k] + 1) + " ('" +
                           std::string(f[static_cast<std::size_t>(col[k])]) +
                           "') is not a finite number"};
      }
    }
    core::Pose p;
    p.time_ns = csv ? static_cast<core::TimestampNs>(std::llround(v[0])) : core::sToNs(v[0]);
    p.position_mm = Eigen::Vector3d(v[1], v[2], v[3]);
    const Eigen::Quaterniond raw(v[4], v[5], v[6], v[7]);
    if (max_norm_error >= 0.0 && std::abs(raw.norm() - 1.0) > max_norm_error) {
      char norm[32];
      std::snprintf(norm, sizeof norm, "%.6g", raw.norm());
      return core::Error{where(what, n + 1) + ": quaternion is not unit (norm " + norm + ")"};
    }
    auto q = core::normalizedQuaternion(raw);
    if (!q) return core::Error{where(what, n + 1) + ": " + q.error().message};
    p.orientation = *q;
    if (!log.samples.empty() && p.time_ns <= log.samples.back().time_ns) {
      return core::Error{where(what, n + 1) + ": time does not increase"};
    }
    log.samples.push_back(p);
  }
  if (log.samples.empty()) return core::Error{std::string(what) + ": no pose samples"};
  return log;
}

namespace {

// MCAP files open with their magic, 0x89 "MCAP".
bool isMcap(std::string_view head) {
  return head.substr(0, 5) == "\x89MCAP";
}

// A run's /head/pose (run.mcap, or its folder), given to the same parser as the CSV it exports
// to, so both are held to the same checks.
core::Result<PoseLog> poseLogFromMcap(const std::filesystem::path& file, double max_norm_error) {
  auto log = core::readTelemetryMcap(file);
  if (!log) return log.error();
  const core::TelemetryTable* head = log->table("head_pose");
  const std::string what = file.string() + " (/head/pose)";
  if (!head) return core::Error{file.string() + ": no head poses (/head/pose) in it"};
  std::string text;
  for (std::size_t i = 0; i < head->columns.size(); ++i) text += (i ? "," : "") + head->columns[i];
  text += '\n';
  char buf[40];
  for (const auto& row : head->rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (row[i].kind == core::TelemetryValue::Kind::kInt) {
        std::snprintf(buf, sizeof buf, "%s%lld", i ? "," : "", static_cast<long long>(row[i].i));
      } else {
        std::snprintf(buf, sizeof buf, "%s%.17g", i ? "," : "", row[i].r);
      }
      text += buf;
    }
    text += '\n';
  }
  return parsePoseLog(text, what, max_norm_error);
}

}  // namespace

core::Result<PoseLog> readPoseLog(const std::filesystem::path& file, double max_norm_error) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) return poseLogFromMcap(file, max_norm_error);
  if (!in) return core::Error{"cannot open pose log " + file.string()};
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (isMcap(text)) return poseLogFromMcap(file, max_norm_error);
  return parsePoseLog(text, file.string(), max_norm_error);
}

core::Pose samplePoseLog(const PoseLog& log, core::TimestampNs time_ns) {
  const auto& s = log.samples;
  if (time_ns <= s.front().time_ns) return s.front();
  if (time_ns >= s.back().time_ns) return s.back();
  const auto hi =
      std::upper_bound(s.begin(), s.end(), time_ns,
                       [](core::TimestampNs t, const core::Pose& p) { return t < p.time_ns; });
  const auto lo = hi - 1;
  const double t =
      static_cast<double>(time_ns - lo->time_ns) / static_cast<double>(hi->time_ns - lo->time_ns);
  core::Pose out = core::interpolate(*lo, *hi, t);
  out.time_ns = time_ns;
  return out;
}

std::string poseLogHeader() {
  return "time_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
}

std::string poseLogRow(const core::Pose& p) {
  char buf[256];
  const int n = std::snprintf(buf, sizeof buf, "%lld,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f\n",
                              static_cast<long long>(p.time_ns), p.position_mm.x(),
                              p.position_mm.y(), p.position_mm.z(), p.orientation.w(),
                              p.orientation.x(), p.orientation.y(), p.orientation.z());
  return std::string(buf, static_cast<std::size_t>(n));
}

}  // namespace periscope::tracking
