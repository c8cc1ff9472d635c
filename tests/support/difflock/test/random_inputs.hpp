#pragma once
// Seeded random draws shared by the property tests (fixed seeds: every run draws the same
// cases). Log-uniform for weights and scales that span decades, uniform otherwise.

#include <cmath>
#include <random>

namespace difflock::test {

/// 10^U(log10 lo, log10 hi); lo, hi > 0.
inline double log_uniform(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log10(lo), std::log10(hi));
  return std::pow(10.0, u(rng));
}

/// U(lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace difflock::test
