// analysis/src/log_readers.cpp — telemetry and thesis logs to poses and timing records.
#include "analysis/log_readers.h"

#include <array>
#include <cmath>

#include "analysis/src/csv_table.h"
#include "core/frames_csv.h"

namespace periscope::analysis {
namespace {

core::Error errorAt(const Table& t, std::size_t row, const std::string& why) {
  return core::Error{t.file.string() + ":" + std::to_string(t.line_numbers[row]) + ": " + why};
}

// Appends `p`, keeping time order: an earlier time is an error, an equal one replaces.
core::Status appendInOrder(std::vector<core::Pose>& poses, const core::Pose& p, const Table& t,
                           std::size_t row) {
  if (!poses.empty()) {
    if (p.time_ns < poses.back().time_ns)
      return errorAt(t, row,
                     "time goes backwards (" + std::to_string(p.time_ns) + " ns after " +
                         std::to_string(poses.back().time_ns) + " ns)");
    if (p.time_ns == poses.back().time_ns) {
      poses.back() = p;
      return {};
    }
  }
  poses.push_back(p);
  return {};
}

core::Result<Eigen::Quaterniond> quaternionAt(const Table& t, std::size_t row, double w, double x,
                                              double y, double z) {
  auto q = core::normalizedQuaternion(Eigen::Quaterniond(w, x, y, z));
  if (!q) return errorAt(t, row, "bad orientation: " + q.error().message);
  return *q;
}

std::vector<std::int64_t> asInt(std::span<const double> v) {
  std::vector<std::int64_t> out;
  out.reserve(v.size());
  for (double d : v) out.push_back(static_cast<std::int64_t>(std::llround(d)));
  return out;
}

// Which field holds each of `letters` (e.g. order "pyr", letters "rpy" -> {2, 0, 1}).
core::Result<std::array<int, 4>> fieldOrder(std::string_view order, std::string_view letters,
                                            std::string_view what) {
  std::array<int, 4> index{-1, -1, -1, -1};
  bool ok = order.size() == letters.size();
  for (std::size_t i = 0; ok && i < order.size(); ++i) {
    const auto at = letters.find(order[i]);
    if (at == std::string_view::npos || index[at] != -1)
      ok = false;
    else
      index[at] = static_cast<int>(i);
  }
  if (!ok)
    return core::Error{std::string(what) + " '" + std::string(order) + "' must use each of '" +
                       std::string(letters) + "' once"};
  return index;
}

}  // namespace

core::Result<PoseLog> readTelemetryPoses(const std::filesystem::path& file) {
  auto table = readTelemetryCsv(file, {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
  if (!table) return table.error();
  const Table& t = *table;
  const auto time = t.column("time_ns"), x = t.column("x_mm"), y = t.column("y_mm"),
             z = t.column("z_mm"), qw = t.column("qw"), qx = t.column("qx"), qy = t.column("qy"),
             qz = t.column("qz");
  std::vector<core::Pose> poses;
  poses.reserve(t.rowCount());
  for (std::size_t r = 0; r < t.rowCount(); ++r) {
    auto q = quaternionAt(t, r, qw[r], qx[r], qy[r], qz[r]);
    if (!q) return q.error();
    core::Pose p;
    p.position_mm = {x[r], y[r], z[r]};
    if (!p.position_mm.allFinite()) return errorAt(t, r, "position is not finite");
    p.orientation = *q;
    p.time_ns = static_cast<core::TimestampNs>(std::llround(time[r]));
    if (auto st = appendInOrder(poses, p, t, r); !st) return st.error();
  }
  return PoseLog{std::move(poses), t.warnings};
}

core::Result<PoseLog> readThesisLog(const std::filesystem::path& file,
                                    const ThesisLogOptions& options) {
  auto euler = fieldOrder(options.euler_order, "rpy", "euler_order");
  if (!euler) return euler.error();
  auto quat = fieldOrder(options.quaternion_order, "wxyz", "quaternion_order");
  if (!quat) return quat.error();
  auto table = readDelimitedNumbers(file);
  if (!table) return table.error();
  const Table& t = *table;
  const std::size_t fields = t.columns.size();
  if (fields != 7 && fields != 8)
    return errorAt(t, 0,
                   std::to_string(fields) +
                       " fields: expected 8 (time x y z and a quaternion) or 7 (time x y z and "
                       "three Euler angles)");
  const double angle_to_deg = options.euler_in_degrees ? 1.0 : 180.0 / core::kPi;
  std::vector<core::Pose> poses;
  poses.reserve(t.rowCount());
  for (std::size_t r = 0; r < t.rowCount(); ++r) {
    auto v = [&](std::size_t c) { return t.values[c][r]; };
    if (!std::isfinite(v(0))) return errorAt(t, r, "time is not finite");
    core::Pose p;
    p.time_ns = core::sToNs(v(0) * options.time_unit_s);
    p.position_mm = {v(1), v(2), v(3)};
    if (!p.position_mm.allFinite()) return errorAt(t, r, "position is not finite");
    if (fields == 8) {
      auto at = [&](int letter) { return v(4 + static_cast<std::size_t>((*quat)[letter])); };
      auto q = quaternionAt(t, r, at(0), at(1), at(2), at(3));
      if (!q) return q.error();
      p.orientation = *q;
    } else {
      auto at = [&](int letter) { return v(4 + static_cast<std::size_t>((*euler)[letter])); };
      const core::EulerZyxDeg e{at(0) * angle_to_deg, at(1) * angle_to_deg, at(2) * angle_to_deg};
      if (!std::isfinite(e.roll_deg) || !std::isfinite(e.pitch_deg) || !std::isfinite(e.yaw_deg))
        return errorAt(t, r, "Euler angle is not finite");
      p.orientation = core::fromEulerZyx(e);
    }
    if (auto st = appendInOrder(poses, p, t, r); !st) return st.error();
  }
  return PoseLog{std::move(poses), t.warnings};
}

core::Result<FramesLog> readFramesCsv(const std::filesystem::path& file) {
  using C = core::FramesColumn;
  constexpr auto name = core::framesColumn;
  const std::array required{name(C::kPoseSampleNs),    name(C::kCaptureNs), name(C::kUploadMs),
                            name(C::kDrawMs),          name(C::kGpuMs),     name(C::kSwapNs),
                            name(C::kMissedVsyncFlag), name(C::kViewQw),    name(C::kViewQx),
                            name(C::kViewQy),          name(C::kViewQz)};
  const std::array optional{name(C::kCameraSeqIndex), name(C::kRobotPoseNs),
                            name(C::kCorrectionDeg), name(C::kHoldFlag)};
  auto table = readTelemetryCsv(file, required, optional);
  if (!table) return table.error();
  const Table& t = *table;
  const auto column = [&](C c) { return t.column(core::framesColumn(c)); };
  FramesLog f;
  f.pose_sample_ns = asInt(column(C::kPoseSampleNs));
  f.capture_ns = asInt(column(C::kCaptureNs));
  f.swap_ns = asInt(column(C::kSwapNs));
  const auto up = column(C::kUploadMs), draw = column(C::kDrawMs), gpu = column(C::kGpuMs);
  f.upload_ms.assign(up.begin(), up.end());
  f.draw_ms.assign(draw.begin(), draw.end());
  f.gpu_ms.assign(gpu.begin(), gpu.end());
  for (double m : column(C::kMissedVsyncFlag)) f.missed_vsync.push_back(m != 0.0);
  const auto qw = column(C::kViewQw), qx = column(C::kViewQx), qy = column(C::kViewQy),
             qz = column(C::kViewQz);
  for (std::size_t r = 0; r < t.rowCount(); ++r) {
    auto q = quaternionAt(t, r, qw[r], qx[r], qy[r], qz[r]);
    if (!q) return q.error();
    f.view.push_back(*q);
  }
  const auto has = [&](C c) { return t.has(core::framesColumn(c)); };
  if (has(C::kCameraSeqIndex)) f.camera_seq_index = asInt(column(C::kCameraSeqIndex));
  if (has(C::kRobotPoseNs)) f.robot_pose_ns = asInt(column(C::kRobotPoseNs));
  if (has(C::kCorrectionDeg)) {
    const auto c = column(C::kCorrectionDeg);
    f.correction_deg.assign(c.begin(), c.end());
  }
  if (has(C::kHoldFlag))
    for (double h : column(C::kHoldFlag)) f.hold.push_back(h != 0.0);
  f.warnings = t.warnings;
  return f;
}

core::Result<CaptureLog> readCaptureCsv(const std::filesystem::path& file) {
  auto table = readTelemetryCsv(file, {"seq_index", "capture_ns", "publish_ns", "dropped_count"});
  if (!table) return table.error();
  CaptureLog c;
  c.seq_index = asInt(table->column("seq_index"));
  c.capture_ns = asInt(table->column("capture_ns"));
  c.publish_ns = asInt(table->column("publish_ns"));
  c.dropped_count = asInt(table->column("dropped_count"));
  c.warnings = table->warnings;
  return c;
}

core::Result<CommandsLog> readCommandsCsv(const std::filesystem::path& file) {
  auto table = readTelemetryCsv(file, {"round_trip_ms"});
  if (!table) return table.error();
  const auto rt = table->column("round_trip_ms");
  return CommandsLog{{rt.begin(), rt.end()}, table->warnings};
}

core::Result<AudioLog> readAudioCsv(const std::filesystem::path& file) {
  constexpr std::string_view kRequired[] = {"underrun_count", "overrun_count"};
  constexpr std::string_view kOptional[] = {"measured_latency_ms", "configured_buffering_ms",
                                            "latency_ms"};
  auto table = readTelemetryCsv(file, kRequired, kOptional);
  if (!table) return table.error();
  const Table& t = *table;
  if (!t.has("configured_buffering_ms") && !t.has("latency_ms"))
    return core::Error{file.string() +
                       ":1: missing column 'configured_buffering_ms' in the header"};
  AudioLog a;
  auto take = [&](std::string_view name, std::vector<double>& out) {
    if (!t.has(name)) return;
    const auto v = t.column(name);
    out.assign(v.begin(), v.end());
  };
  take("measured_latency_ms", a.measured_latency_ms);
  take("configured_buffering_ms", a.configured_buffering_ms);
  if (!t.has("configured_buffering_ms")) take("latency_ms", a.legacy_latency_ms);
  a.underrun_count = asInt(t.column("underrun_count"));
  a.overrun_count = asInt(t.column("overrun_count"));
  a.warnings = t.warnings;
  return a;
}

}  // namespace periscope::analysis
