// analysis/src/experiment_grid.cpp — the experiment grid, one row per run, and its tables.
#include "analysis/experiment_grid.h"

#include <fmt/format.h>

#include <algorithm>

#include "robotlink/movel_model.h"

namespace periscope::analysis {

namespace {

std::string_view protocolName(robotlink::SimProtocol p) {
  return core::enumName(robotlink::kSimProtocolNames, p);
}

}  // namespace

std::string ExperimentSetting::name() const {
  return fmt::format("{}_{}_p{}_reproj-{}", protocolName(robot),
                     robot == robotlink::SimProtocol::kEgm ? "nozone" : zone, prediction_ms,
                     reprojection ? "on" : "off");
}

std::vector<std::string> ExperimentSetting::overrides() const {
  std::vector<std::string> o = {"robot.mode=sim",
                                "robot.sim.protocol=" + std::string(protocolName(robot))};
  if (robot == robotlink::SimProtocol::kRapid) o.push_back("robot.sim.movel_zone=" + zone);
  if (prediction_ms > 0) {
    o.push_back("run.prediction=true");
    o.push_back(fmt::format("prediction.horizon_ms={}", prediction_ms));
  } else {
    o.push_back("run.prediction=false");
  }
  o.push_back(std::string("run.reprojection=") + (reprojection ? "true" : "false"));
  return o;
}

core::Result<std::vector<ExperimentSetting>> experimentGrid(const GridChoice& c) {
  if (c.robots.empty() || c.predictions_ms.empty() || c.reprojections.empty())
    return core::Error{"experiment grid: robot, prediction and reprojection need a value each"};
  std::vector<robotlink::SimProtocol> robots;
  for (const auto& r : c.robots) {
    auto p = core::enumValue(robotlink::kSimProtocolNames, r);
    if (!p) return core::Error{"experiment grid: robot '" + r + "': expected rapid or egm"};
    robots.push_back(*p);
  }
  for (const auto& z : c.zones)
    if (!robotlink::zoneRadiusMm(z))
      return core::Error{"experiment grid: zone '" + z +
                         "': expected fine or zN (z1, z5, z10, ...)"};
  for (int p : c.predictions_ms)
    if (p < 0 || p > 100)
      return core::Error{fmt::format("experiment grid: prediction {} ms: expected 0..100", p)};
  const bool wants_rapid =
      std::find(robots.begin(), robots.end(), robotlink::SimProtocol::kRapid) != robots.end();
  if (wants_rapid && c.zones.empty())
    return core::Error{"experiment grid: rapid needs at least one zone"};

  std::vector<ExperimentSetting> grid;
  for (const auto robot : robots) {
    const std::vector<std::string> zones =
        robot == robotlink::SimProtocol::kEgm ? std::vector<std::string>{"-"} : c.zones;
    for (const auto& zone : zones)
      for (int p : c.predictions_ms)
        for (bool reproj : c.reprojections) grid.push_back({robot, zone, p, reproj});
  }
  return grid;
}

namespace {

const analysis::TrackingResult* findTracking(const analysis::AnalysisResults& r,
                                             std::string_view prefix) {
  for (const auto& t : r.tracking)
    if (t.title.rfind(prefix, 0) == 0) return &t;
  return nullptr;
}

std::optional<double> tauMs(const analysis::TrackingResult* t) {
  if (!t || t->reliable_axes == 0) return std::nullopt;
  return t->tau_median_reliable_s * 1e3;
}

std::string ms(const std::optional<double>& v) {
  return v ? fmt::format("{:.1f}", *v) : std::string("-");
}

}  // namespace

ExperimentRow experimentRow(const ExperimentSetting& s, const analysis::AnalysisResults& r,
                            const std::vector<analysis::Distribution>& stages) {
  ExperimentRow row;
  row.setting = s;
  std::vector<std::string> missing;
  if (const auto* robot = findTracking(r, "head vs robot")) {
    row.psi_total = robot->metrics.psi_total;
    row.seconds = robot->metrics.duration_s;
    row.tau_head_robot_ms = tauMs(robot);
  } else {
    missing.push_back("no head vs robot");
  }
  if (const auto* view = findTracking(r, "head vs displayed view")) {
    row.tau_head_view_ms = tauMs(view);
    row.psi_view = view->metrics.psi_total;
    const auto& yaw = view->delay[static_cast<int>(analysis::Axis::kYaw)];
    if (yaw.reliable) row.tau_head_view_yaw_ms = yaw.delay_s * 1e3;
  } else {
    missing.push_back("no head vs view");
  }
  if (r.frames) {
    row.frames = r.frames->frame_count;
  } else {
    missing.push_back("no frames.csv");
  }
  bool have_mtp = false;
  for (const auto& d : stages) {
    if (d.name.rfind("motion-to-photon", 0) == 0) {
      row.mtp_p50_ms = d.p50;
      row.mtp_p99_ms = d.p99;
      have_mtp = !d.samples.empty();
    } else if (d.name == "glass-to-glass") {
      row.g2g_p50_ms = d.p50;
    }
  }
  if (!have_mtp) missing.push_back("no motion-to-photon samples");
  for (const auto& m : missing) row.note += (row.note.empty() ? "" : "; ") + m;
  return row;
}

std::string markdownTable(const std::vector<ExperimentRow>& rows) {
  std::string s =
      "| setting | robot | zone | prediction ms | reprojection | Ψ total | Ψ view | τ head→robot "
      "ms | "
      "τ head→view ms | τ head→view yaw ms | MTP p50 ms | MTP p99 ms | G2G p50 ms | frames |\n"
      "|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const auto& st = r.setting;
    s += fmt::format(
        "| {} | {} | {} | {} | {} | {:.1f} | {:.1f} | {} | {} | {} | {:.2f} | {:.2f} | {:.2f} | {} "
        "|\n",
        st.name(), st.robot == robotlink::SimProtocol::kEgm ? "EGM" : "MoveL", st.zone,
        st.prediction_ms, st.reprojection ? "on" : "off", r.psi_total, r.psi_view,
        ms(r.tau_head_robot_ms), ms(r.tau_head_view_ms), ms(r.tau_head_view_yaw_ms), r.mtp_p50_ms,
        r.mtp_p99_ms, r.g2g_p50_ms, r.frames);
  }
  s += "\nΨ: area between head and robot curves summed over x, y, z (mm·s) and roll, pitch, yaw "
       "(deg·s); Ψ view: the same for the displayed view's roll, pitch, yaw. τ: cross-correlation "
       "delay, median of the reliable axes; '-' = no reliable "
       "delay. MTP: head pose sample → swap; G2G: camera capture → swap.\n";
  return s;
}

std::string csvTable(const std::vector<ExperimentRow>& rows) {
  auto num = [](const std::optional<double>& v) {
    return v ? fmt::format("{:.3f}", *v) : std::string();
  };
  std::string s =
      "setting,robot,zone,prediction_ms,reprojection_flag,seconds,frames,psi_total,psi_view,"
      "tau_head_robot_ms,tau_head_view_ms,tau_head_view_yaw_ms,mtp_p50_ms,mtp_p99_ms,g2g_p50_ms,"
      "note\n";
  for (const auto& r : rows) {
    const auto& st = r.setting;
    s += fmt::format(
        "{},{},{},{},{},{:.3f},{},{:.3f},{:.3f},{},{},{},{:.3f},{:.3f},{:.3f},\"{}\"\n", st.name(),
        protocolName(st.robot), st.zone, st.prediction_ms, st.reprojection ? 1 : 0, r.seconds,
        r.frames, r.psi_total, r.psi_view, num(r.tau_head_robot_ms), num(r.tau_head_view_ms),
        num(r.tau_head_view_yaw_ms), r.mtp_p50_ms, r.mtp_p99_ms, r.g2g_p50_ms, r.note);
  }
  return s;
}

}  // namespace periscope::analysis
