// analysis/src/run_analysis.cpp — finds a run's logs, reads them and computes every figure.
#include "analysis/run_analysis.h"

#include <algorithm>
#include <fstream>
#include <map>

#include "analysis/src/mcap_input.h"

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

// The inputs sorted by kind: the run's streams by file name, thesis logs in command-line order,
// and the other files found in a run folder.
struct SortedInputs {
  std::map<std::string, fs::path> streams;  // known stream file name -> path
  std::vector<fs::path> thesis_logs;
  std::vector<std::string> ignored;

  bool has(const char* name) const { return streams.count(name) != 0; }
  const fs::path& stream(const char* name) const { return streams.at(name); }
};

core::Result<SortedInputs> sortInputs(std::span<const fs::path> inputs) {
  SortedInputs in;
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
          in.streams[f.filename().string()] = f;
        else
          in.ignored.push_back(f.string());
      }
    } else if (fs::is_regular_file(input, ec)) {
      if (isKnownStream(input))
        in.streams[input.filename().string()] = input;
      else
        in.thesis_logs.push_back(input);
    } else {
      return core::Error{input.string() + ": no such file or directory"};
    }
  }
  return in;
}

// Notes the ignored files and leaves out the streams without records.
void noteSkippedInputs(SortedInputs& in, AnalysisResults& out) {
  for (const std::string& f : in.ignored)
    out.notes.push_back(f +
                        " is not a telemetry stream (docs/telemetry.md); ignored (give a thesis "
                        "log by its file name)");
  for (auto it = in.streams.begin(); it != in.streams.end();) {
    if (noCompleteRecords(it->second)) {
      out.notes.push_back(it->second.string() + " has no records; skipped");
      it = in.streams.erase(it);
    } else {
      ++it;
    }
  }
}

// The tracking options of one pair: the follower turned into the reference's frame by
// R_ref_follower, angles seen from R_operator_ref's axes.
TrackingOptions pairOptions(const AnalyzeOptions& options, const Eigen::Quaterniond& R_ref_follower,
                            const Eigen::Quaterniond& R_operator_ref, bool fit_offsets) {
  TrackingOptions o = options.tracking;
  o.R_ref_follower = R_ref_follower;
  o.R_operator_ref = R_operator_ref;
  o.offsets.reset();
  o.fit_offsets = fit_offsets;
  return o;
}

Eigen::Quaterniond R_hmd_base(const AnalyzeOptions& options) {
  return options.R_base_hmd.normalized().conjugate();
}

core::Status compare(const std::string& title, const std::vector<core::Pose>& reference,
                     const std::vector<core::Pose>& follower, const TrackingOptions& o,
                     AnalysisResults& out) {
  auto r = analyzeTracking(title, reference, follower, o);
  if (!r) return r.error();
  out.tracking.push_back(std::move(*r));
  return {};
}

// The run's pose streams; read once, they serve the pose pairs and the displayed-view pair.
struct PoseStreams {
  std::optional<std::vector<core::Pose>> head, target, state;
};

core::Result<PoseStreams> readPoseStreams(const SortedInputs& in, AnalysisResults& out) {
  PoseStreams p;
  const auto read = [&](const char* name,
                        std::optional<std::vector<core::Pose>>& into) -> core::Status {
    if (!in.has(name)) return {};
    out.sources.push_back(in.stream(name).string());
    auto log = readTelemetryPoses(in.stream(name));
    if (!log) return log.error();
    take(out.warnings, log->warnings);
    into = std::move(log->poses);
    return {};
  };
  if (auto st = read("head_pose.csv", p.head); !st) return st.error();
  if (auto st = read("robot_target.csv", p.target); !st) return st.error();
  if (auto st = read("robot_state.csv", p.state); !st) return st.error();
  return p;
}

core::Status comparePoseStreams(const PoseStreams& p, const AnalyzeOptions& options,
                                AnalysisResults& out) {
  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  if (p.head && p.state) {
    if (auto st = compare("head vs robot (head_pose → robot_state)", *p.head, *p.state,
                          pairOptions(options, R_hmd_base(options), identity, true), out);
        !st)
      return st;
  } else if (p.head || p.state) {
    out.notes.push_back("head vs robot not compared: needs both head_pose.csv and robot_state.csv");
  }
  if (p.target && p.state) {
    // Both camera poses in the base frame; the camera has the HMD's axes, so seen from the
    // HMD's axes the angles are the operator's.
    if (auto st =
            compare("robot target vs actual (robot_target → robot_state)", *p.target, *p.state,
                    pairOptions(options, identity, R_hmd_base(options), false), out);
        !st)
      return st;
  }
  return {};
}

core::Status compareThesisLogs(const std::vector<fs::path>& logs, const AnalyzeOptions& options,
                               AnalysisResults& out) {
  if (logs.size() % 2 != 0)
    return core::Error{logs.back().string() +
                       ": a thesis-style log needs a partner (give the head log, then the robot "
                       "log)"};
  for (std::size_t i = 0; i + 1 < logs.size(); i += 2) {
    auto ref = readThesisLog(logs[i], options.thesis_reference);
    if (!ref) return ref.error();
    auto fol = readThesisLog(logs[i + 1], options.thesis_follower);
    if (!fol) return fol.error();
    take(out.warnings, ref->warnings);
    take(out.warnings, fol->warnings);
    out.sources.push_back(logs[i].string());
    out.sources.push_back(logs[i + 1].string());
    // As the thesis recorded them: the Oculus log in the HMD frame, the RAPID log in the base
    // frame (wobj0), so the robot log is turned into the HMD frame like robot_state.csv.
    if (auto st = compare(
            logs[i].filename().string() + " vs " + logs[i + 1].filename().string(), ref->poses,
            fol->poses,
            pairOptions(options, R_hmd_base(options), Eigen::Quaterniond::Identity(), true), out);
        !st)
      return st;
  }
  return {};
}

// frames.csv: the frame-timing figures and, with the head's poses, what the operator saw.
core::Status analyzeFrames(const SortedInputs& in,
                           const std::optional<std::vector<core::Pose>>& head,
                           const AnalyzeOptions& options, AnalysisResults& out) {
  if (!in.has("frames.csv")) return {};
  out.sources.push_back(in.stream("frames.csv").string());
  auto f = readFramesCsv(in.stream("frames.csv"));
  if (!f) return f.error();
  take(out.warnings, f->warnings);
  out.frames = frameStats(*f);
  if (!head) return {};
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
  if (view.size() < 2) {
    out.notes.push_back(
        "head vs displayed view not compared: fewer than two frames showed "
        "a camera image");
    return {};
  }
  TrackingOptions o =
      pairOptions(options, R_hmd_base(options), Eigen::Quaterniond::Identity(), true);
  o.compare_axes = {false, false, false, true, true, true};
  return compare("head vs displayed view (head_pose → frames view_q)", *head, view, o, out);
}

core::Status analyzeCaptureAndCommands(const SortedInputs& in, AnalysisResults& out) {
  if (in.has("capture.csv")) {
    out.sources.push_back(in.stream("capture.csv").string());
    auto c = readCaptureCsv(in.stream("capture.csv"));
    if (!c) return c.error();
    take(out.warnings, c->warnings);
    out.capture = captureStats(*c);
  }
  if (in.has("commands.csv")) {
    out.sources.push_back(in.stream("commands.csv").string());
    auto c = readCommandsCsv(in.stream("commands.csv"));
    if (!c) return c.error();
    take(out.warnings, c->warnings);
    out.command_round_trip = makeDistribution("command round trip", "ms", c->round_trip_ms);
  }
  return {};
}

core::Status analyzeAudio(const SortedInputs& in, AnalysisResults& out) {
  if (!in.has("audio.csv")) return {};
  const std::string file = in.stream("audio.csv").string();
  out.sources.push_back(file);
  auto a = readAudioCsv(in.stream("audio.csv"));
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
    out.notes.push_back(file +
                        " is an older audio log: its latency_ms is the measured round trip only "
                        "when one was set, otherwise the configured buffering");
  }
  out.audio_underruns = a->underrun_count.back() - a->underrun_count.front();
  out.audio_overruns = a->overrun_count.back() - a->overrun_count.front();
  out.audio_rows = a->underrun_count.size();
  return {};
}

bool nothingAnalysed(const AnalysisResults& out) {
  return out.tracking.empty() && !out.frames && !out.capture && !out.command_round_trip &&
         out.audio_rows == 0;
}

core::Error nothingToAnalyse(std::span<const fs::path> inputs, std::size_t ignored_count) {
  std::string given;
  for (const fs::path& p : inputs) given += (given.empty() ? "" : ", ") + p.string();
  std::string why = "nothing to analyse in " + given +
                    ": expected telemetry CSV files (docs/telemetry.md) or two thesis logs";
  if (ignored_count > 0)
    why += " (ignored " + std::to_string(ignored_count) +
           " other file(s); name thesis logs on the command line)";
  return core::Error{why};
}

core::Result<AnalysisResults> analyzeSorted(SortedInputs& in, std::span<const fs::path> inputs,
                                            const AnalyzeOptions& options, AnalysisResults& out) {
  auto poses = readPoseStreams(in, out);
  if (!poses) return poses.error();
  if (auto st = comparePoseStreams(*poses, options, out); !st) return st.error();
  if (auto st = compareThesisLogs(in.thesis_logs, options, out); !st) return st.error();
  if (auto st = analyzeFrames(in, poses->head, options, out); !st) return st.error();
  if (auto st = analyzeCaptureAndCommands(in, out); !st) return st.error();
  if (auto st = analyzeAudio(in, out); !st) return st.error();
  if (nothingAnalysed(out)) return nothingToAnalyse(inputs, in.ignored.size());
  return std::move(out);
}

}  // namespace

core::Result<AnalysisResults> analyzeInputs(std::span<const fs::path> inputs,
                                            const AnalyzeOptions& options) {
  // A run.mcap goes through the CSV readers by way of its export, so both formats give the
  // same figures from one code path.
  auto mcap = McapInputs::exportAll(inputs);
  if (!mcap) return mcap.error();
  auto sorted = sortInputs(mcap->inputs());
  if (!sorted) return sorted.error();
  AnalysisResults out;
  take(out.warnings, mcap->warnings());
  noteSkippedInputs(*sorted, out);
  auto result = analyzeSorted(*sorted, inputs, options, out);
  if (!result) return result;
  for (auto& s : result->sources) s = mcap->sourceName(s);
  for (auto& n : result->notes) n = mcap->rewritePaths(n);
  for (auto& w : result->warnings) w = mcap->rewritePaths(w);
  return result;
}

}  // namespace periscope::analysis
