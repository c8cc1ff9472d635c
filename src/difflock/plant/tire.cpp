#include "difflock/plant/tire.hpp"

#include <algorithm>

namespace difflock::plant {

bool builtin_surface(std::string_view name, Surface& out) noexcept {
  // MathWorks "Tire-Road Interaction (Magic Formula)" typical coefficients (B, C, D, E).
  if (name == "dry")
    out = {10.0, 1.9, 0.97, 1.0, false};
  else if (name == "wet")
    out = {12.0, 2.3, 1.0, 0.82, false};
  else if (name == "snow")
    out = {5.0, 2.0, 1.0, 0.3, true};
  else if (name == "ice")
    out = {4.0, 2.0, 1.0, 0.1, false};
  // Loose gravel: the snow shape, mu scaled by the map mu(d) (assumption, DESIGN 3.3).
  else if (name == "gravel")
    out = {5.0, 2.0, 1.0, 0.2, true};
  else
    return false;
  return true;
}

double slip_for_force_fraction(const Surface& s, double fraction) noexcept {
  // Peak of sin(C atan(.)) is at argument atan(.) = pi/(2C); find the rising-branch slip by
  // bisection (the shape is monotone on [0, kappa_peak]).
  //
  // The peak is the best of the grid k = 1e-3 i, i = 1..4000 (first maximum). The shape is
  // unimodal in k for every built-in surface (u(k) rises monotonically and C atan(u) stays
  // below 3 pi / 2), so a coarse scan every kCoarse points brackets the grid maximum within
  // one coarse step either side, and the fine scan of that bracket (in increasing order,
  // strict >) returns exactly the point the full 4000-point scan returns, at ~1/20 of the
  // cost (init_steady_state runs this for every wheel at every run start).
  constexpr int kGridPoints = 4000;
  constexpr double kGridStep = 1e-3;
  constexpr int kCoarse = 50;
  constexpr int kBisectionSteps = 200;
  double lo = 0.0, hi = 0.0;
  {
    int best_c = 0;
    double best_cf = 0.0;
    for (int i = kCoarse; i <= kGridPoints; i += kCoarse) {
      const double f = magic_formula_shape(s.B, s.C, s.E, kGridStep * i);
      if (f > best_cf) {
        best_cf = f;
        best_c = i;
      }
    }
    const int first = std::max(1, best_c - kCoarse);
    const int last = std::min(kGridPoints, best_c + kCoarse);
    double best_k = 0.0, best_f = 0.0;
    for (int i = first; i <= last; ++i) {
      const double k = kGridStep * i;
      const double f = magic_formula_shape(s.B, s.C, s.E, k);
      if (f > best_f) {
        best_f = f;
        best_k = k;
      }
    }
    hi = best_k;
    if (fraction >= 1.0) return hi;
  }
  // Once lo and hi are adjacent doubles the midpoint equals one of them and nothing changes
  // any more: stop there (same result as running all kBisectionSteps).
  for (int i = 0; i < kBisectionSteps; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if (magic_formula_shape(s.B, s.C, s.E, mid) < fraction)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace difflock::plant
