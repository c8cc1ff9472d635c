#include "difflock/plant/tire.hpp"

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
  constexpr int kBisectionSteps = 200;
  double lo = 0.0, hi = 0.0;
  {
    // Locate the peak by bracketing on a fine grid then bisection on the derivative sign.
    double best_k = 0.0, best_f = 0.0;
    for (int i = 1; i <= 4000; ++i) {
      const double k = 1e-3 * i;
      const double f = magic_formula_shape(s.B, s.C, s.E, k);
      if (f > best_f) {
        best_f = f;
        best_k = k;
      }
    }
    hi = best_k;
    if (fraction >= 1.0) return hi;
  }
  for (int i = 0; i < kBisectionSteps; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (magic_formula_shape(s.B, s.C, s.E, mid) < fraction)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace difflock::plant
