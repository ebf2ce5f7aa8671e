// audio/latency_search.cpp — low-to-high search for the lowest clean latency; the ladders.
#include "audio/src/latency_search.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>

namespace periscope::audio {

namespace {
constexpr std::array<double, 10> kBridgeLadderMs{1.0, 1.5, 2.0,  3.0,  4.0,
                                                 5.0, 7.0, 10.0, 15.0, 20.0};
constexpr std::array<double, 11> kDeviceLadderMs{2.0,  3.0,  4.0,  6.0,  8.0,  12.0,
                                                 16.0, 24.0, 32.0, 64.0, 100.0};

std::string describe(double ms, const LatencyTrial& t) {
  char buf[96];
  if (!t.ran)
    std::snprintf(buf, sizeof buf, "%.2f ms: no callbacks", ms);
  else if (t.clean())
    std::snprintf(buf, sizeof buf, "%.2f ms: clean", ms);
  else
    std::snprintf(buf, sizeof buf, "%.2f ms: %llu underruns, %llu overruns", ms,
                  static_cast<unsigned long long>(t.underruns),
                  static_cast<unsigned long long>(t.overruns));
  return buf;
}

std::vector<double> sortedUnique(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  v.erase(
      std::unique(v.begin(), v.end(), [](double a, double b) { return std::fabs(a - b) < 1e-6; }),
      v.end());
  return v;
}
}  // namespace

LatencySearchResult searchLowestClean(std::span<const double> candidates_ms, std::size_t max_trials,
                                      const std::function<LatencyTrial(double)>& trial) {
  assert(!candidates_ms.empty() && max_trials >= 1 && "searchLowestClean needs candidates");
  LatencySearchResult r;
  for (std::size_t i = 0; i < candidates_ms.size() && r.tried < max_trials; ++i) {
    const LatencyTrial t = trial(candidates_ms[i]);
    ++r.tried;
    if (!r.summary.empty()) r.summary += ", ";
    r.summary += describe(candidates_ms[i], t);
    r.chosen = i;
    if (t.clean()) {
      r.clean = true;
      return r;
    }
  }
  // Nothing clean: the highest candidate is the safest there is (tried or not).
  r.chosen = candidates_ms.size() - 1;
  return r;
}

std::vector<double> bridgeLadderMs(double floor_frames, double rate_hz, double max_ms) {
  const double floor_ms = 1e3 * floor_frames / rate_hz;
  std::vector<double> v{std::min(floor_ms, max_ms)};
  for (double ms : kBridgeLadderMs)
    if (ms > floor_ms && ms <= max_ms) v.push_back(ms);
  return sortedUnique(std::move(v));
}

std::vector<double> deviceLadderMs(double default_low_ms, double max_ms) {
  std::vector<double> v;
  for (double ms : kDeviceLadderMs)
    if (ms <= max_ms) v.push_back(ms);
  if (default_low_ms > 0 && default_low_ms <= max_ms) v.push_back(default_low_ms);
  if (v.empty()) v.push_back(max_ms);
  return sortedUnique(std::move(v));
}

}  // namespace periscope::audio
