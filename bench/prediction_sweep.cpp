// bench/prediction_sweep.cpp — the predictor against the naive baseline over many corpus seeds.
//
// Judging on one seed proves little; this scores candidate `[prediction]` settings over a grid
// of seeds × rates × noise levels × classes × horizons and prints, per class and horizon, the
// worst ratio to the naive baseline (RMS, and max against the 1.2× allowance) with the seed that
// gave it. Each line read from stdin (or one empty candidate, the defaults, without --stdin) is
// a candidate: space-separated `key=value` overrides of `[prediction]`.
//
//   prediction_sweep [--seeds 1-20] [--rates 500,1000] [--noise 0.005,0.01,0.02]
//                    [--duration-s 20] [--classes natural,fast,turns,tremor] [--stdin] [--table]
//                    [key=value ...]
//   prediction_sweep --logs a.csv,b.csv [--rate-hz 1000] [--stdin] [key=value ...]
// With --logs, each recorded pose log (scripts/head-motion-corpus.py writes real ones) is scored
// against itself, at its own rate or resampled by slerp to --rate-hz, per log and horizon; the
// rule is the same (RMS ≤ naive RMS, max ≤ 1.2 × naive max).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "tracking/head_motion_corpus.h"
#include "tracking/pose_log.h"
#include "tracking/pose_predictor.h"
#include "tracking/prediction_eval.h"

namespace {

using namespace periscope;
using namespace periscope::tracking;

const std::vector<double> kHorizonsMs{20.0, 40.0, 95.0};

// One trace with its truth at every scored target precomputed, and the naive scores, so that
// many candidates share the expensive part.
struct ScoredTrace {
  MotionClass motion;
  std::uint64_t seed;
  double rate_hz, noise_deg;
  std::vector<core::Pose> samples;
  std::vector<Eigen::Vector3d> gyro;
  std::vector<std::vector<Eigen::Quaterniond>> truth;  // [horizon][sample]
  std::vector<AngularErrorStats> naive;
  std::size_t first_scored = 0;
};

struct Acc {
  double sum_sq = 0, max = 0;
  std::size_t n = 0;
  void add(double e) {
    sum_sq += e * e;
    max = std::max(max, e);
    ++n;
  }
  AngularErrorStats stats() const { return {std::sqrt(sum_sq / double(n)), max, n}; }
};

ScoredTrace prepare(MotionClass motion, std::uint64_t seed, double rate_hz, double noise_deg,
                    double duration_s) {
  const HeadMotionTrace trace({.motion = motion,
                               .seed = seed,
                               .rate_hz = rate_hz,
                               .noise_deg = noise_deg,
                               .duration_s = duration_s});
  ScoredTrace out{motion, seed, rate_hz, noise_deg, {}, {}, {}, {}, 0};
  for (const auto& s : trace.samples()) {
    out.samples.push_back(s.measured);
    out.gyro.push_back(s.gyro_rad_s);
  }
  const core::TimestampNs from = out.samples.front().time_ns + core::sToNs(0.5);
  while (out.samples[out.first_scored].time_ns < from) ++out.first_scored;
  NaivePredictor naive;
  std::vector<Acc> acc(kHorizonsMs.size());
  out.truth.resize(kHorizonsMs.size());
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    naive.addSample(out.samples[i]);
    if (i < out.first_scored) continue;
    for (std::size_t k = 0; k < kHorizonsMs.size(); ++k) {
      const auto target = out.samples[i].time_ns + core::msToNs(kHorizonsMs[k]);
      const auto want = trace.truth(target).orientation;
      out.truth[k].push_back(want);
      acc[k].add(
          core::radToDeg(core::angularDistanceRad(naive.predictAt(target).orientation, want)));
    }
  }
  for (const auto& a : acc) out.naive.push_back(a.stats());
  return out;
}

std::vector<AngularErrorStats> score(const PredictionConfig& config, const ScoredTrace& t) {
  PosePredictor pred(config);
  std::vector<Acc> acc(kHorizonsMs.size());
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    pred.addSample(t.samples[i]);
    if (i < t.first_scored) continue;
    for (std::size_t k = 0; k < kHorizonsMs.size(); ++k) {
      const auto got = pred.predictAt(t.samples[i].time_ns + core::msToNs(kHorizonsMs[k]));
      acc[k].add(core::radToDeg(
          core::angularDistanceRad(got->orientation, t.truth[k][i - t.first_scored])));
    }
  }
  std::vector<AngularErrorStats> out;
  for (const auto& a : acc) out.push_back(a.stats());
  return out;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(std::stod(item));
  return out;
}

bool parseConfig(const std::vector<std::string>& overrides, PredictionConfig& config) {
  toml::table input;
  for (const auto& o : overrides) {
    if (auto st = core::applyConfigOverride(input, "prediction." + o); !st) {
      std::fprintf(stderr, "%s\n", st.error().message.c_str());
      return false;
    }
  }
  core::ConfigBinder binder(&input);
  auto section = binder.section("prediction", "");
  bindPredictionConfig(section, config);
  if (auto st = binder.finish(); !st) {
    std::fprintf(stderr, "%s\n", st.error().message.c_str());
    return false;
  }
  return true;
}

struct Worst {
  double ratio = 0;
  std::uint64_t seed = 0;
  double rate_hz = 0, noise_deg = 0;
};

void report(const std::string& name, const PredictionConfig& config,
            const std::vector<ScoredTrace>& traces, bool table) {
  // [class][horizon]
  Worst rms[4][3], max[4][3];
  double worst_natural_40 = 0, worst_fast_40 = 0;
  for (const auto& t : traces) {
    const auto s = score(config, t);
    const auto c = static_cast<std::size_t>(t.motion);
    for (std::size_t k = 0; k < kHorizonsMs.size(); ++k) {
      const double r = s[k].rms_deg / t.naive[k].rms_deg;
      const double m = s[k].max_deg / (1.2 * t.naive[k].max_deg);
      if (r > rms[c][k].ratio) rms[c][k] = {r, t.seed, t.rate_hz, t.noise_deg};
      if (m > max[c][k].ratio) max[c][k] = {m, t.seed, t.rate_hz, t.noise_deg};
      if (table) {
        std::printf(
            "| %-7s | seed %2llu | %4.0f Hz | %.4g° | %2.0f ms | naive %7.3f / %7.3f | "
            "default %7.3f / %7.3f |\n",
            std::string(motionClassName(t.motion)).c_str(), static_cast<unsigned long long>(t.seed),
            t.rate_hz, t.noise_deg, kHorizonsMs[k], t.naive[k].rms_deg, t.naive[k].max_deg,
            s[k].rms_deg, s[k].max_deg);
      }
    }
    if (t.noise_deg == 0.01 && t.motion == MotionClass::kNatural)
      worst_natural_40 = std::max(worst_natural_40, s[1].rms_deg);
    if (t.noise_deg == 0.01 && t.motion == MotionClass::kFast)
      worst_fast_40 = std::max(worst_fast_40, s[1].rms_deg);
  }
  double overall = 0;
  std::printf("candidate: %s\n", name.empty() ? "(defaults)" : name.c_str());
  std::printf("  worst over the grid: RMS / naive RMS, and max / (1.2 × naive max); rule: ≤ 1\n");
  for (std::size_t c = 0; c < 4; ++c) {
    std::printf("  %-7s", std::string(motionClassName(kMotionClasses[c])).c_str());
    for (std::size_t k = 0; k < 3; ++k) {
      std::printf("  %2.0f ms rms %.3f (s%llu %4.0f %.4g) max %.3f (s%llu %4.0f %.4g)",
                  kHorizonsMs[k], rms[c][k].ratio, static_cast<unsigned long long>(rms[c][k].seed),
                  rms[c][k].rate_hz, rms[c][k].noise_deg, max[c][k].ratio,
                  static_cast<unsigned long long>(max[c][k].seed), max[c][k].rate_hz,
                  max[c][k].noise_deg);
      overall = std::max({overall, rms[c][k].ratio, max[c][k].ratio});
    }
    std::printf("\n");
  }
  std::printf("  at 40 ms, 0.01°: natural RMS ≤ %.3f° (goal 0.12), fast RMS ≤ %.3f° (goal 2.0)\n",
              worst_natural_40, worst_fast_40);
  std::printf("  WORST %.4f  %s\n", overall, name.c_str());
  std::fflush(stdout);
}

// A recorded log, scored against itself (interpolated), as `periscope predict` does.
struct LogTrace {
  std::string name;
  PoseLog log;
  std::vector<core::Pose> samples;  // the log's, or resampled
};

std::vector<core::Pose> resampled(const PoseLog& log, double rate_hz) {
  std::vector<core::Pose> out;
  const auto n = static_cast<std::size_t>(core::nsToS(log.endNs() - log.startNs()) * rate_hz) + 1;
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(
        samplePoseLog(log, log.startNs() + core::sToNs(static_cast<double>(i) / rate_hz)));
  return out;
}

void reportLogs(const std::string& name, const PredictionConfig& config,
                const std::vector<LogTrace>& logs) {
  double overall = 0;
  std::printf("candidate: %s\n", name.empty() ? "(defaults)" : name.c_str());
  for (const auto& t : logs) {
    const auto truth = [&t](core::TimestampNs at) -> std::optional<core::Pose> {
      if (at > t.log.endNs()) return std::nullopt;
      return samplePoseLog(t.log, at);
    };
    const auto e = evaluatePrediction(config, t.samples, nullptr, truth, kHorizonsMs);
    std::printf("  %-28s", t.name.c_str());
    for (const auto& h : e) {
      const double r = h.predictor.rms_deg / h.naive.rms_deg;
      const double m = h.predictor.max_deg / h.naive.max_deg;
      std::printf("  %2.0f ms rms %.3f max %.3f worse %4.1f%%", h.horizon_ms, r, m,
                  100.0 * h.worse_than_naive_share);
      overall = std::max({overall, r, m / 1.2});
    }
    std::printf("  glitches %zu repeats %zu\n", e.front().glitches, e.front().repeats);
  }
  std::printf("  WORST %.4f  %s\n", overall, name.c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> seeds_range{1, 20}, rates{500, 1000}, noises{0.005, 0.01, 0.02};
  double duration_s = 20.0;
  bool from_stdin = false, table = false;
  std::vector<std::string> overrides;
  std::vector<MotionClass> classes(kMotionClasses.begin(), kMotionClasses.end());
  std::vector<LogTrace> logs;
  double log_rate_hz = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--seeds") {
      const std::string v = next();
      const auto dash = v.find('-');
      seeds_range = dash == std::string::npos ? std::vector<double>{std::stod(v), std::stod(v)}
                                              : std::vector<double>{std::stod(v.substr(0, dash)),
                                                                    std::stod(v.substr(dash + 1))};
    } else if (a == "--rates") {
      rates = parseList(next());
    } else if (a == "--noise") {
      noises = parseList(next());
    } else if (a == "--duration-s") {
      duration_s = std::stod(next());
    } else if (a == "--classes") {
      classes.clear();
      std::stringstream ss(next());
      for (std::string item; std::getline(ss, item, ',');)
        for (MotionClass m : kMotionClasses)
          if (motionClassName(m) == item) classes.push_back(m);
    } else if (a == "--logs") {
      std::stringstream ss(next());
      for (std::string file; std::getline(ss, file, ',');) {
        auto log = readPoseLog(file, 1e-3);
        if (!log) {
          std::fprintf(stderr, "%s\n", log.error().message.c_str());
          return 1;
        }
        logs.push_back({file.substr(file.find_last_of('/') + 1), std::move(*log), {}});
      }
    } else if (a == "--rate-hz") {
      log_rate_hz = std::stod(next());
    } else if (a == "--stdin") {
      from_stdin = true;
    } else if (a == "--table") {
      table = true;
    } else if (a.find('=') != std::string::npos) {
      overrides.push_back(a);
    } else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  for (auto& t : logs)
    t.samples = log_rate_hz > 0.0 ? resampled(t.log, log_rate_hz) : t.log.samples;
  std::vector<ScoredTrace> traces;
  if (logs.empty())
    for (auto seed = static_cast<std::uint64_t>(seeds_range[0]);
         seed <= static_cast<std::uint64_t>(seeds_range[1]); ++seed)
      for (double rate : rates)
        for (double noise : noises)
          for (MotionClass m : classes) traces.push_back(prepare(m, seed, rate, noise, duration_s));

  auto run = [&](const std::vector<std::string>& o) {
    PredictionConfig config;
    if (!parseConfig(o, config)) return false;
    std::string name;
    for (const auto& s : o) name += (name.empty() ? "" : " ") + s;
    if (logs.empty())
      report(name, config, traces, table);
    else
      reportLogs(name, config, logs);
    return true;
  };
  if (!from_stdin) return run(overrides) ? 0 : 1;
  for (std::string line; std::getline(std::cin, line);) {
    std::vector<std::string> o = overrides;
    std::stringstream ss(line);
    for (std::string w; ss >> w;) o.push_back(w);
    if (!run(o)) return 1;
  }
  return 0;
}
