// analysis/src/run_analysis.cpp — finds a run's logs, reads them and computes every figure.
#include "analysis/run_analysis.h"

#include <algorithm>
#include <fstream>
#include <map>

namespace periscope::analysis {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kKnownStreams[] = {
    "head_pose.csv", "robot_state.csv", "robot_target.csv", "frames.csv",
    "capture.csv",   "commands.csv",    "audio.csv",        "telemetry_summary.csv"};

bool isKnownStream(const fs::path& p) {
  const std::string name = p.filename().string();
  return std::find(std::begin(kKnownStreams), std::end(kKnownStreams), name) !=
         std::end(kKnownStreams);
}

// A stream with a header and no complete records is what a run writes for a stage that never
// ran (no robot connected, say), or one killed before its first row was whole: skipped with a
// note. A file without even a header is broken and left for its parser to reject.
bool noCompleteRecords(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, line) || line.find_first_not_of(" \t\r") == std::string::npos) return false;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos && !in.eof()) return false;
  return true;
}

void take(std::vector<std::string>& into, const std::vector<std::string>& from) {
  into.insert(into.end(), from.begin(), from.end());
}

}  // namespace

core::Result<AnalysisResults> analyzeInputs(std::span<const fs::path> inputs,
                                            const AnalyzeOptions& options) {
  AnalysisResults out;
  std::map<std::string, fs::path> streams;  // known stream file name -> path
  std::vector<fs::path> thesis_logs;
  std::vector<std::string> ignored;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(input, ec))
        if (entry.is_regular_file()) files.push_back(entry.path());
      if (ec) return core::Error{input.string() + ": cannot list the directory: " + ec.message()};
      std::sort(files.begin(), files.end());
      // Only the streams a run writes: notes, old reports or logs left in a run folder are not
      // guessed at (a thesis log is named on the command line).
      for (const fs::path& f : files) {
        if (isKnownStream(f))
          streams[f.filename().string()] = f;
        else
          ignored.push_back(f.string());
      }
    } else if (fs::is_regular_file(input, ec)) {
      if (isKnownStream(input))
        streams[input.filename().string()] = input;
      else
        thesis_logs.push_back(input);
    } else {
      return core::Error{input.string() + ": no such file or directory"};
    }
  }
  for (const std::string& f : ignored)
    out.notes.push_back(f +
                        " is not a telemetry stream (docs/telemetry.md); ignored (give a thesis "
                        "log by its file name)");

  for (auto it = streams.begin(); it != streams.end();) {
    if (noCompleteRecords(it->second)) {
      out.notes.push_back(it->second.string() + " has no records; skipped");
      it = streams.erase(it);
    } else {
      ++it;
    }
  }
  auto has = [&](const char* name) { return streams.count(name) != 0; };
  auto poses = [&](const char* name) -> core::Result<std::vector<core::Pose>> {
    out.sources.push_back(streams[name].string());
    auto log = readTelemetryPoses(streams[name]);
    if (!log) return log.error();
    take(out.warnings, log->warnings);
    return std::move(log->poses);
  };

  std::optional<std::vector<core::Pose>> head, target, state;
  if (has("head_pose.csv")) {
    auto p = poses("head_pose.csv");
    if (!p) return p.error();
    head = std::move(*p);
  }
  if (has("robot_target.csv")) {
    auto p = poses("robot_target.csv");
    if (!p) return p.error();
    target = std::move(*p);
  }
  if (has("robot_state.csv")) {
    auto p = poses("robot_state.csv");
    if (!p) return p.error();
    state = std::move(*p);
  }
  const Eigen::Quaterniond R_hmd_base = options.R_base_hmd.normalized().conjugate();

  if (head && state) {
    TrackingOptions o = options.tracking;
    o.R_ref_follower = R_hmd_base;
    o.R_operator_ref = Eigen::Quaterniond::Identity();
    o.offsets.reset();
    o.fit_offsets = true;
    auto r = analyzeTracking("head vs robot (head_pose → robot_state)", *head, *state, o);
    if (!r) return r.error();
    out.tracking.push_back(std::move(*r));
  } else if (head || state) {
    out.notes.push_back("head vs robot not compared: needs both head_pose.csv and robot_state.csv");
  }
  if (target && state) {
    TrackingOptions o = options.tracking;
    o.R_ref_follower = Eigen::Quaterniond::Identity();
    // Both camera poses in the base frame; the camera has the HMD's axes, so seen from the
    // HMD's axes the angles are the operator's.
    o.R_operator_ref = R_hmd_base;
    o.offsets.reset();
    o.fit_offsets = false;
    auto r =
        analyzeTracking("robot target vs actual (robot_target → robot_state)", *target, *state, o);
    if (!r) return r.error();
    out.tracking.push_back(std::move(*r));
  }

  if (thesis_logs.size() % 2 != 0)
    return core::Error{thesis_logs.back().string() +
                       ": a thesis-style log needs a partner (give the head log, then the robot "
                       "log)"};
  for (std::size_t i = 0; i + 1 < thesis_logs.size(); i += 2) {
    auto ref = readThesisLog(thesis_logs[i], options.thesis_reference);
    if (!ref) return ref.error();
    auto fol = readThesisLog(thesis_logs[i + 1], options.thesis_follower);
    if (!fol) return fol.error();
    take(out.warnings, ref->warnings);
    take(out.warnings, fol->warnings);
    out.sources.push_back(thesis_logs[i].string());
    out.sources.push_back(thesis_logs[i + 1].string());
    // As the thesis recorded them: the Oculus log in the HMD frame, the RAPID log in the base
    // frame (wobj0), so the robot log is turned into the HMD frame like robot_state.csv.
    TrackingOptions o = options.tracking;
    o.R_ref_follower = R_hmd_base;
    o.R_operator_ref = Eigen::Quaterniond::Identity();
    o.offsets.reset();
    o.fit_offsets = true;
    auto r = analyzeTracking(
        thesis_logs[i].filename().string() + " vs " + thesis_logs[i + 1].filename().string(),
        ref->poses, fol->poses, o);
    if (!r) return r.error();
    out.tracking.push_back(std::move(*r));
  }

  if (has("frames.csv")) {
    out.sources.push_back(streams["frames.csv"].string());
    auto f = readFramesCsv(streams["frames.csv"]);
    if (!f) return f.error();
    take(out.warnings, f->warnings);
    out.frames = frameStats(*f);
    if (head) {
      // What the operator saw, at the time it was shown, against the head: orientation only.
      std::vector<core::Pose> view;
      for (std::size_t i = 0; i < f->swap_ns.size(); ++i) {
        if (f->capture_ns[i] == 0) continue;  // no camera frame yet: the view is a placeholder
        core::Pose p;
        p.time_ns = f->swap_ns[i];
        p.orientation = f->view[i];
        if (!view.empty() && p.time_ns <= view.back().time_ns) continue;  // repeated swap time
        view.push_back(p);
      }
      TrackingOptions o = options.tracking;
      o.R_ref_follower = R_hmd_base;
      o.R_operator_ref = Eigen::Quaterniond::Identity();
      o.offsets.reset();
      o.fit_offsets = true;
      o.compare_axes = {false, false, false, true, true, true};
      if (view.size() < 2) {
        out.notes.push_back(
            "head vs displayed view not compared: fewer than two frames showed "
            "a camera image");
      } else {
        auto r =
            analyzeTracking("head vs displayed view (head_pose → frames view_q)", *head, view, o);
        if (!r) return r.error();
        out.tracking.push_back(std::move(*r));
      }
    }
  }
  if (has("capture.csv")) {
    out.sources.push_back(streams["capture.csv"].string());
    auto c = readCaptureCsv(streams["capture.csv"]);
    if (!c) return c.error();
    take(out.warnings, c->warnings);
    out.capture = captureStats(*c);
  }
  if (has("commands.csv")) {
    out.sources.push_back(streams["commands.csv"].string());
    auto c = readCommandsCsv(streams["commands.csv"]);
    if (!c) return c.error();
    take(out.warnings, c->warnings);
    out.command_round_trip = makeDistribution("command round trip", "ms", c->round_trip_ms);
  }
  if (has("audio.csv")) {
    out.sources.push_back(streams["audio.csv"].string());
    auto a = readAudioCsv(streams["audio.csv"]);
    if (!a) return a.error();
    take(out.warnings, a->warnings);
    Distribution measured =
        makeDistribution("audio latency (measured)", "ms", a->measured_latency_ms);
    if (!measured.samples.empty()) out.audio_latency = std::move(measured);
    if (!a->configured_buffering_ms.empty())
      out.audio_buffering =
          makeDistribution("audio configured buffering", "ms", a->configured_buffering_ms);
    if (!a->legacy_latency_ms.empty()) {
      out.audio_buffering = makeDistribution("audio latency_ms (older log: measured or configured)",
                                             "ms", a->legacy_latency_ms);
      out.notes.push_back(streams["audio.csv"].string() +
                          " is an older audio log: its latency_ms is the measured round trip only "
                          "when one was set, otherwise the configured buffering");
    }
    out.audio_underruns = a->underrun_count.back() - a->underrun_count.front();
    out.audio_overruns = a->overrun_count.back() - a->overrun_count.front();
    out.audio_rows = a->underrun_count.size();
  }

  if (out.tracking.empty() && !out.frames && !out.capture && !out.command_round_trip &&
      out.audio_rows == 0) {
    std::string given;
    for (const fs::path& p : inputs) given += (given.empty() ? "" : ", ") + p.string();
    std::string why = "nothing to analyse in " + given +
                      ": expected telemetry CSV files (docs/telemetry.md) or two thesis logs";
    if (!ignored.empty())
      why += " (ignored " + std::to_string(ignored.size()) +
             " other file(s); name thesis logs on the command line)";
    return core::Error{why};
  }
  return out;
}

}  // namespace periscope::analysis
