// analysis/delay.h — τ: the delay of a follower signal behind a reference (thesis eq. 10).
//
// Matlab's finddelay (the thesis's tool) returns whole samples and a silent 0 when nothing
// correlates. Here: the normalised cross-correlation r(k) (Pearson's r of the overlapping parts
// at each lag k, so short overlaps are not penalised), its peak refined to a fraction of a
// sample by a parabola through the three samples around it, p = (α − γ) / (2(α − 2β + γ)), and a
// confidence, the peak-to-sidelobe ratio PSR = (r_peak − mean(side)) / std(side), where side is
// every lag outside the main lobe (the run of lags around the peak above the midpoint between
// r_peak and min r). The estimate is reliable only if all of these hold, and `reason` says which
// failed otherwise:
//   both signals vary; r_peak >= min_correlation and r_peak is significant for N_eff (below);
//   the peak is inside the lag window, not on its edge; r falls from the peak by at least
//   min_contrast; PSR >= min_peak_to_sidelobe.
// Significance: Fisher's transform atanh(r) · sqrt(N_eff − 3) is standard normal for unrelated
// signals, so r is significant when r >= tanh(significance_z / sqrt(N_eff − 3)) — always below
// 1, so a long enough run of strongly correlated motion passes. A short run fails this test
// whatever its r; `needed_duration_s` then says how long a run of similar motion would pass.
// Sign as finddelay(reference, follower): positive when the follower lags the reference.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace periscope::analysis {

struct DelayOptions {
  double max_lag_s = 1.0;             // search ±max_lag_s (the thesis saw up to 0.5 s)
  double min_correlation = 0.5;       // Pearson r at the peak
  double min_contrast = 0.1;          // r_peak − min r over the window
  double min_peak_to_sidelobe = 2.0;  // PSR
  // Smooth signals have few independent samples, and two unrelated slow drifts correlate by
  // chance: the peak must also reach tanh(significance_z / sqrt(N_eff − 3)), N_eff by Bartlett's
  // formula N / (1 + 2 Σ ρ_ref(k) ρ_fol(k)) summed over lags while the product stays positive.
  double significance_z = 3.0;
};

struct DelayEstimate {
  bool reliable = false;
  double delay_s = 0.0;            // meaningful only if reliable
  double peak_correlation = 0.0;   // r at the integer peak
  double peak_to_sidelobe = 0.0;   // PSR (0 when there are no side lobes to compare)
  double effective_samples = 0.0;  // N_eff (see DelayOptions::significance_z)
  double significant_r = 1.0;      // the r the peak needed for N_eff (1: N_eff <= 3)
  // The run was too short for its N_eff: about how long (s) a run of the same kind of motion
  // needs to be for this peak to be significant. 0 when length was not the problem.
  double needed_duration_s = 0.0;
  std::string reason;  // why it is not reliable; empty if it is
};

// The smallest significant r for N_eff independent samples at `z`; 1 when N_eff <= 3.
double significantCorrelation(double effective_samples, double z);
// The N_eff at which `r` becomes significant at `z` (r clamped below 1).
double samplesForSignificance(double r, double z);

// r(k) for k = −max_lag..max_lag (index k + max_lag); 0 where a part has no variance.
std::vector<double> normalizedCrossCorrelation(std::span<const double> reference,
                                               std::span<const double> follower, int max_lag);

// Both signals uniformly sampled at `sample_period_s`, same length.
DelayEstimate estimateDelay(std::span<const double> reference, std::span<const double> follower,
                            double sample_period_s, const DelayOptions& options = {});

}  // namespace periscope::analysis
