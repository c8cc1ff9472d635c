#pragma once
// Longitudinal Magic Formula tire (DESIGN.md section 3.3, thesis 2.1.4).
//
//   F_x = mu_peak * F_z * sin(C * atan(B k - E (B k - atan(B k))))
//
// with the shape (B, C, E) of a surface and its peak friction mu_peak (the MathWorks
// "Tire-Road Interaction (Magic Formula)" typical values give D = mu_peak). The slip is
// regularized at low speed, k = (r w - v) / max(|v|, v_min), and the force follows the
// steady-state value with the relaxation-length lag tau = sigma / max(|v|, v_min).

#include <cmath>
#include <string>
#include <string_view>

namespace difflock::plant {

/// Shape coefficients of one surface and its peak friction coefficient (D).
struct Surface {
  double B = 10.0;
  double C = 1.9;
  double E = 0.97;
  double mu_peak = 1.0;
  /// Loose surfaces (gravel, snow) use the gravel rolling-resistance coefficient.
  bool loose = false;
};

/// Built-in surfaces: "dry", "wet", "snow", "ice", "gravel" (snow shape, mu from the map).
/// Returns false when `name` is unknown.
bool builtin_surface(std::string_view name, Surface& out) noexcept;
/// Names accepted by builtin_surface().
inline constexpr const char* kSurfaceNames[] = {"dry", "wet", "snow", "ice", "gravel"};

/// Normalized Magic Formula: F_x / (mu_peak F_z) for slip `kappa` (odd in kappa).
/// Exact shortcuts keep the step cheap: with E = 1 the argument is atan(B k) itself, and
/// with C = 2, sin(2 atan u) = 2u / (1 + u^2) (ice, snow and gravel need one atan).
inline double magic_formula_shape(double B, double C, double E, double kappa) noexcept {
  const double bk = B * kappa;
  const double u = E == 1.0 ? std::atan(bk) : bk - E * (bk - std::atan(bk));
  if (C == 2.0) return 2.0 * u / (1.0 + u * u);
  return std::sin(C * std::atan(u));
}

/// Steady-state longitudinal force [N] for slip `kappa`, peak friction `mu` and load `Fz_N`.
inline double tire_force_N(const Surface& s, double mu, double Fz_N, double kappa) noexcept {
  return mu * Fz_N * magic_formula_shape(s.B, s.C, s.E, kappa);
}

/// Regularized slip (r w - v) / max(|v|, v_min).
inline double slip_ratio(double omega_radps, double r_m, double v_mps, double v_min_mps) noexcept {
  return (r_m * omega_radps - v_mps) / std::fmax(std::fabs(v_mps), v_min_mps);
}

/// Slip in [0, kappa_peak] at which the steady force equals `fraction` (0..1) of the peak;
/// used to start wheels at steady state. Returns the peak slip when `fraction` >= 1.
double slip_for_force_fraction(const Surface& s, double fraction) noexcept;

}  // namespace difflock::plant
