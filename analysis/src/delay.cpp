// analysis/src/delay.cpp — normalised cross-correlation, parabolic peak, peak-to-sidelobe ratio.
#include "analysis/delay.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>

namespace periscope::analysis {
namespace {

std::string format(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// Bartlett's effective sample count for the correlation of two autocorrelated series.
double effectiveSamples(std::span<const double> a, std::span<const double> b, int max_lag) {
  const std::size_t n = a.size();
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  auto autocorr = [n](std::span<const double> v, double m, std::size_t k, double var) {
    double s = 0.0;
    for (std::size_t i = 0; i + k < n; ++i) s += (v[i] - m) * (v[i + k] - m);
    return s / var;
  };
  const double va = autocorr(a, ma, 0, 1.0), vb = autocorr(b, mb, 0, 1.0);
  if (!(va > 0.0) || !(vb > 0.0)) return 0.0;
  double sum = 0.0;
  for (std::size_t k = 1; k < n && k <= static_cast<std::size_t>(max_lag); ++k) {
    const double product = autocorr(a, ma, k, va) * autocorr(b, mb, k, vb);
    if (product <= 0.0) break;
    sum += product;
  }
  return static_cast<double>(n) / (1.0 + 2.0 * sum);
}

}  // namespace

double significantCorrelation(double effective_samples, double z) {
  if (!(effective_samples > 3.0)) return 1.0;
  return std::tanh(z / std::sqrt(effective_samples - 3.0));
}

double samplesForSignificance(double r, double z) {
  const double f = std::atanh(std::clamp(r, 1e-6, 1.0 - 1e-9));
  return 3.0 + (z / f) * (z / f);
}

std::vector<double> normalizedCrossCorrelation(std::span<const double> reference,
                                               std::span<const double> follower, int max_lag) {
  assert(reference.size() == follower.size() && "normalizedCrossCorrelation: sizes differ");
  const auto n = static_cast<std::ptrdiff_t>(reference.size());
  std::vector<double> r(static_cast<std::size_t>(2 * max_lag + 1), 0.0);
  if (n < 2) return r;
  // Remove the global means first so the per-lag sums below do not cancel catastrophically.
  double ma = 0.0, mb = 0.0;
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    ma += reference[static_cast<std::size_t>(i)];
    mb += follower[static_cast<std::size_t>(i)];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  std::vector<double> a(reference.begin(), reference.end()), b(follower.begin(), follower.end());
  for (double& v : a) v -= ma;
  for (double& v : b) v -= mb;
  // Prefix sums give each overlap's sums and sums of squares in O(1).
  std::vector<double> sa(static_cast<std::size_t>(n) + 1, 0.0), sa2(sa), sb(sa), sb2(sa);
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    sa[u + 1] = sa[u] + a[u];
    sa2[u + 1] = sa2[u] + a[u] * a[u];
    sb[u + 1] = sb[u] + b[u];
    sb2[u + 1] = sb2[u] + b[u] * b[u];
  }
  for (int k = -max_lag; k <= max_lag; ++k) {
    // Pairs (a[i], b[i + k]) with both indices valid.
    const std::ptrdiff_t i0 = std::max<std::ptrdiff_t>(0, -k);
    const std::ptrdiff_t i1 = std::min<std::ptrdiff_t>(n, n - k);  // exclusive
    const std::ptrdiff_t m = i1 - i0;
    if (m < 2) continue;
    double sab = 0.0;
    const double* pa = a.data() + i0;
    const double* pb = b.data() + i0 + k;
    for (std::ptrdiff_t i = 0; i < m; ++i) sab += pa[i] * pb[i];
    const auto ua0 = static_cast<std::size_t>(i0), ua1 = static_cast<std::size_t>(i1);
    const auto ub0 = static_cast<std::size_t>(i0 + k), ub1 = static_cast<std::size_t>(i1 + k);
    const double md = static_cast<double>(m);
    const double suma = sa[ua1] - sa[ua0], sumb = sb[ub1] - sb[ub0];
    const double va = (sa2[ua1] - sa2[ua0]) - suma * suma / md;
    const double vb = (sb2[ub1] - sb2[ub0]) - sumb * sumb / md;
    const double cov = sab - suma * sumb / md;
    if (va > 0.0 && vb > 0.0) r[static_cast<std::size_t>(k + max_lag)] = cov / std::sqrt(va * vb);
  }
  return r;
}

DelayEstimate estimateDelay(std::span<const double> reference, std::span<const double> follower,
                            double sample_period_s, const DelayOptions& options) {
  assert(reference.size() == follower.size() && "estimateDelay: sizes differ");
  assert(sample_period_s > 0.0 && "estimateDelay: sample period must be positive");
  DelayEstimate e;
  const std::size_t n = reference.size();
  if (n < 8) {
    e.reason = "too few samples (" + std::to_string(n) + ")";
    return e;
  }
  auto varies = [](std::span<const double> v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return *hi - *lo > 1e-9 * std::max(1.0, std::max(std::abs(*lo), std::abs(*hi)));
  };
  if (!varies(reference) || !varies(follower)) {
    e.reason = "a signal is constant";
    return e;
  }
  const int max_lag = std::clamp(static_cast<int>(std::lround(options.max_lag_s / sample_period_s)),
                                 2, static_cast<int>(n / 2));
  const std::vector<double> r = normalizedCrossCorrelation(reference, follower, max_lag);
  const std::size_t peak =
      static_cast<std::size_t>(std::max_element(r.begin(), r.end()) - r.begin());
  const double r_peak = r[peak];
  const double r_min = *std::min_element(r.begin(), r.end());
  e.peak_correlation = r_peak;

  // Main lobe: the run around the peak above the midpoint between peak and minimum.
  const double mid = 0.5 * (r_peak + r_min);
  std::size_t lo = peak, hi = peak;
  while (lo > 0 && r[lo - 1] > mid) --lo;
  while (hi + 1 < r.size() && r[hi + 1] > mid) ++hi;
  double sum = 0.0, sum2 = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (i >= lo && i <= hi) continue;
    sum += r[i];
    sum2 += r[i] * r[i];
    ++count;
  }
  if (count >= 3) {
    const double mean = sum / static_cast<double>(count);
    const double var = std::max(0.0, sum2 / static_cast<double>(count) - mean * mean);
    e.peak_to_sidelobe = var > 0.0 ? (r_peak - mean) / std::sqrt(var) : 0.0;
  }

  // Sub-sample refinement (also gives an estimate for an unreliable result's diagnostics).
  double frac = 0.0;
  if (peak > 0 && peak + 1 < r.size()) {
    const double alpha = r[peak - 1], beta = r[peak], gamma = r[peak + 1];
    const double denom = alpha - 2.0 * beta + gamma;
    if (denom < 0.0) frac = std::clamp(0.5 * (alpha - gamma) / denom, -0.5, 0.5);
  }
  e.delay_s = (static_cast<double>(peak) - max_lag + frac) * sample_period_s;

  e.effective_samples = effectiveSamples(reference, follower, max_lag);
  e.significant_r = significantCorrelation(e.effective_samples, options.significance_z);
  if (r_peak < options.min_correlation) {
    e.reason = format("peak correlation %.3f is below %.3f", r_peak, options.min_correlation);
  } else if (r_peak < e.significant_r) {
    const double duration_s = static_cast<double>(n - 1) * sample_period_s;
    const double needed = samplesForSignificance(r_peak, options.significance_z);
    e.needed_duration_s = e.effective_samples > 0.0 ? duration_s * needed / e.effective_samples
                                                    : std::numeric_limits<double>::infinity();
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "the run is too short for a significant delay: %.1f s holds only %.1f "
                  "independent samples of this motion; peak r %.3f needs %.1f (significant r "
                  "%.3f), about %.0f s of similar motion",
                  duration_s, e.effective_samples, r_peak, needed, e.significant_r,
                  std::ceil(e.needed_duration_s));
    e.reason = buf;
  } else if (peak == 0 || peak + 1 == r.size()) {
    e.reason = format("the peak is at the edge of the ±%.0f ms lag window (%.0f ms)",
                      max_lag * sample_period_s * 1e3, e.delay_s * 1e3);
  } else if (r_peak - r_min < options.min_contrast) {
    e.reason = format("the correlation hardly varies with lag (%.3f to %.3f)", r_min, r_peak);
  } else if (count < 3) {
    e.reason = "no side lobes inside the lag window to judge the peak against";
  } else if (e.peak_to_sidelobe < options.min_peak_to_sidelobe) {
    e.reason = format("peak-to-sidelobe ratio %.2f is below %.2f", e.peak_to_sidelobe,
                      options.min_peak_to_sidelobe);
  } else {
    e.reliable = true;
  }
  return e;
}

}  // namespace periscope::analysis
