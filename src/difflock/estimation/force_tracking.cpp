// Analysis of estimated against true forces (force_tracking.hpp): design time, may throw.
#include "difflock/estimation/force_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace difflock::estimation {

namespace {

double mean(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x)
    s += v;
  return s / static_cast<double>(x.size());
}

}  // namespace

ForceTracking force_tracking(std::span<const std::vector<double>> truth,
                             std::span<const std::vector<double>> estimate, double dt_s,
                             double max_lag_s) {
  if (truth.empty() || truth.size() != estimate.size())
    throw std::invalid_argument("force_tracking: need as many estimate as truth channels");
  if (!(dt_s > 0.0) || !(max_lag_s >= 0.0))
    throw std::invalid_argument("force_tracking: dt_s must be > 0 and max_lag_s >= 0");
  const std::size_t n = truth[0].size();
  for (std::size_t c = 0; c < truth.size(); ++c)
    if (truth[c].size() != n || estimate[c].size() != n)
      throw std::invalid_argument("force_tracking: every channel needs the same sample count");
  const auto max_shift = static_cast<std::size_t>(std::floor(max_lag_s / dt_s + 1e-9));
  if (n == 0 || 2 * max_shift >= n)
    throw std::invalid_argument("force_tracking: the max lag must be under half the samples");

  ForceTracking out;
  out.samples = n * truth.size();
  double sq = 0.0;
  for (std::size_t c = 0; c < truth.size(); ++c)
    for (std::size_t k = 0; k < n; ++k) {
      const double e = estimate[c][k] - truth[c][k];
      sq += e * e;
    }
  out.rms_error_N = std::sqrt(sq / static_cast<double>(out.samples));

  std::vector<double> mt(truth.size()), me(truth.size());
  double var_t = 0.0, var_e = 0.0;
  for (std::size_t c = 0; c < truth.size(); ++c) {
    mt[c] = mean(truth[c]);
    me[c] = mean(estimate[c]);
    for (std::size_t k = 0; k < n; ++k) {
      var_t += (truth[c][k] - mt[c]) * (truth[c][k] - mt[c]);
      var_e += (estimate[c][k] - me[c]) * (estimate[c][k] - me[c]);
    }
  }
  // c(s) for shifts s = 0..max_shift (+1 for the parabola's right neighbour when possible).
  const std::size_t last = std::min(max_shift + 1, n - 1);
  std::vector<double> cc(last + 1, 0.0);
  for (std::size_t s = 0; s <= last; ++s) {
    double acc = 0.0;
    for (std::size_t c = 0; c < truth.size(); ++c)
      for (std::size_t k = 0; k + s < n; ++k)
        acc += (estimate[c][k + s] - me[c]) * (truth[c][k] - mt[c]);
    cc[s] = acc / static_cast<double>(n - s);
  }
  std::size_t best = 0;
  for (std::size_t s = 1; s <= max_shift; ++s)
    if (cc[s] > cc[best]) best = s;
  double shift = static_cast<double>(best);
  if (best > 0 && best + 1 <= last) {
    const double a = cc[best - 1], b = cc[best], c = cc[best + 1];
    const double den = a - 2.0 * b + c;
    if (den < 0.0) shift += 0.5 * (a - c) / den;  // vertex of the parabola, within ±½
  }
  out.lag_s = shift * dt_s;
  // The raw sum of products at the lag over the full-length sums of squares.
  const double norm = std::sqrt(var_t * var_e);
  out.correlation = norm > 0.0 ? cc[best] * static_cast<double>(n - best) / norm
                               : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace difflock::estimation
