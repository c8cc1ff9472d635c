#pragma once
// How well an estimated force follows the true one (analysis, design time; issue 16 item 2):
// RMS error and lag of an estimate against the truth sampled on the same uniform grid.
//
// Definitions (both over the samples given, the caller picks the window):
//  - RMS error (N): sqrt(mean((F̂_k − F_k)²)), no shift.
//  - Lag (s): the delay τ ≥ 0 that maximizes the cross-correlation of the estimate with the
//    truth, c(τ) = Σ_k (F̂_{k+τ/dt} − mean F̂)(F_k − mean F) over the overlap, divided by the
//    overlap length (a biased estimate, so long shifts with few samples cannot win by
//    chance); τ runs over whole samples in [0, max_lag_s] and the peak is refined by a
//    parabola through the best sample and its neighbours. An estimator that reproduces the
//    truth delayed by d has lag d; one that leads (or is uncorrelated) has lag 0.
// Several channels (e.g. the three transformed force differences) pool into one lag by
// summing their cross-correlations (each channel weighted by its own variance, i.e. a
// channel with larger swings counts more), and into one RMS error over all samples.

#include <span>
#include <vector>

namespace difflock::estimation {

struct ForceTracking {
  double rms_error_N = 0.0;
  double lag_s = 0.0;
  /// Normalized cross-correlation at the (whole-sample) lag, in [−1, 1]; NaN without
  /// variance in either signal.
  double correlation = 0.0;
  std::size_t samples = 0;
};

/// One channel pair or several (truth[i], estimate[i] of equal length per channel i; all
/// channels on the grid of step dt_s). Throws std::invalid_argument for mismatched lengths,
/// no samples, dt_s ≤ 0, max_lag_s < 0 or a max lag of more than half the samples.
ForceTracking force_tracking(std::span<const std::vector<double>> truth,
                             std::span<const std::vector<double>> estimate, double dt_s,
                             double max_lag_s);

}  // namespace difflock::estimation
