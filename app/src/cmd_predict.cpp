// app/src/cmd_predict.cpp — `periscope predict`: score head-pose prediction on a recorded pose log.
//
// Feeds the log's samples in time order to the naive baseline (constant velocity from a 10 ms
// finite difference), the predictor with its built-in defaults, and the predictor as configured
// (config file and --set), and prints RMS / max angular error per horizon against the log's own
// pose at the target time (interpolated between keys). Operators tune `[prediction]` on their
// recordings with it: `periscope --set prediction.jerk_density_deg2_s5=1e6 predict --log f.csv`.
// With --rate-hz the log is first resampled (slerp between keys) to that rate, to show what a
// faster or slower pose source would give; the truth stays the log as recorded.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "app/src/commands.h"
#include "tracking/pose_log.h"
#include "tracking/prediction_eval.h"

namespace periscope::app {
namespace {

// A recorded quaternion may carry rounding (9 decimals in Periscope's CSV, fewer in the
// thesis's logs); anything further from unit than this is a broken log, not rounding.
constexpr double kMaxQuaternionNormError = 1e-3;
constexpr double kWarmupS = 0.5;

struct Options {
  std::string log;
  std::vector<double> horizons_ms{20.0, 40.0, 95.0};
  double rate_hz = 0.0;  // 0: the log's own samples
};

// The log's pose every 1/rate_hz from its first sample to its last.
std::vector<core::Pose> resample(const tracking::PoseLog& log, double rate_hz) {
  std::vector<core::Pose> out;
  const double span_s = core::nsToS(log.endNs() - log.startNs());
  const auto n = static_cast<std::size_t>(span_s * rate_hz) + 1;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(tracking::samplePoseLog(
        log, log.startNs() + core::sToNs(static_cast<double>(i) / rate_hz)));
  return out;
}

void printTable(const Options& o, const std::vector<tracking::HorizonErrors>& defaults,
                const std::vector<tracking::HorizonErrors>& configured) {
  std::printf("%10s  %8s  %17s  %17s  %17s  %13s\n", "horizon_ms", "scored", "naive", "default",
              "configured", "default_worse");
  for (std::size_t k = 0; k < o.horizons_ms.size(); ++k) {
    const auto& d = defaults[k];
    const auto& c = configured[k];
    std::printf("%10.1f  %8zu  %8.3f / %6.3f  %8.3f / %6.3f  %8.3f / %6.3f  %12.1f%%\n",
                d.horizon_ms, d.naive.count, d.naive.rms_deg, d.naive.max_deg, d.predictor.rms_deg,
                d.predictor.max_deg, c.predictor.rms_deg, c.predictor.max_deg,
                100.0 * d.worse_than_naive_share);
  }
  // default_worse: the share of scored samples where the default's error exceeds naive's.
  const auto& d = defaults.front();
  const auto& c = configured.front();
  std::printf(
      "samples treated as glitches: default %zu, configured %zu; stale repeats ignored: "
      "default %zu, configured %zu\n",
      d.glitches, c.glitches, d.repeats, c.repeats);
}

void runPredict(const Options& o, CommandContext& ctx) {
  auto loaded = ctx.loadConfig();
  if (!loaded) return;
  auto log = tracking::readPoseLog(o.log, kMaxQuaternionNormError);
  if (!log) {
    spdlog::error("predict: {}", log.error().message);
    ctx.exit_code = 1;
    return;
  }
  const double span_s = core::nsToS(log->endNs() - log->startNs());
  if (log->samples.size() < 3 || span_s <= kWarmupS) {
    spdlog::error("predict: {}: {} samples over {:.3f} s; need more than {} s to score", o.log,
                  log->samples.size(), span_s, kWarmupS);
    ctx.exit_code = 1;
    return;
  }
  const auto samples = o.rate_hz > 0.0 ? resample(*log, o.rate_hz) : log->samples;
  const auto truth = [&log](core::TimestampNs t) -> std::optional<core::Pose> {
    if (t > log->endNs()) return std::nullopt;
    return tracking::samplePoseLog(*log, t);
  };
  const auto defaults = tracking::evaluatePrediction(tracking::PredictionConfig{}, samples, nullptr,
                                                     truth, o.horizons_ms, kWarmupS);
  const auto configured = tracking::evaluatePrediction(loaded->config.prediction, samples, nullptr,
                                                       truth, o.horizons_ms, kWarmupS);
  std::printf("%s: %zu samples over %.1f s (%.0f Hz mean%s); angular error in degrees, RMS / max\n",
              o.log.c_str(), samples.size(), span_s,
              static_cast<double>(samples.size() - 1) / span_s,
              o.rate_hz > 0.0 ? ", resampled by slerp" : "");
  std::printf(
      "configured: model = %s%s\n",
      std::string(core::enumName(tracking::kPredictionModelNames, loaded->config.prediction.model))
          .c_str(),
      ctx.overrides.empty() ? "" : " (with --set)");
  printTable(o, defaults, configured);
  std::fflush(stdout);
}

}  // namespace

void addPredictCommand(CLI::App& app, CommandContext& ctx) {
  auto* cmd = app.add_subcommand(
      "predict", "Score head-pose prediction (configured, default, naive) on a recorded pose log");
  auto o = std::make_shared<Options>();
  cmd->add_option("--log", o->log,
                  "Pose log: `periscope record-pose` CSV or the thesis's `t x y z q1 q2 q3 q4`")
      ->required();
  cmd->add_option("--horizon-ms", o->horizons_ms, "Horizons to score, milliseconds (comma list)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--rate-hz", o->rate_hz,
                  "Resample the log by slerp to this pose-source rate before scoring, Hz "
                  "(the truth stays the log as recorded)")
      ->check(CLI::Range(1.0, 10000.0));
  cmd->callback([&ctx, o] { runPredict(*o, ctx); });
}

}  // namespace periscope::app
