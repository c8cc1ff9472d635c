#pragma once
// Longitudinal Magic Formula tire (DESIGN.md section 3.3, thesis 2.1.4).
//
//   F_x = mu_peak * F_z * sin(C * atan(B k - E (B k - atan(B k))))
//
// with the shape (B, C, E) of a surface and its peak friction mu_peak (the MathWorks
// "Tire-Road Interaction (Magic Formula)" typical values give D = mu_peak). The slip is
// the transient slip k' of the relaxation-length model (Pacejka's transient slip: the
// contact-patch deflection u = sigma k' obeys du/dt = (r w - v) - |v| u / sigma), so in a
// steady state k' = (r w - v) / |v| and at standstill the tire is a spring, with the
// low-speed damping below.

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

/// Low-speed damping of the transient-slip tire (Pacejka, Tire and Vehicle Dynamics, the
/// low-speed correction of the transient slip model): at standstill the deflection state is
/// an undamped spring (stiffness B C mu Fz / sigma), so the slip seen by the Magic Formula
/// gets a damper term k_eff = k' + fade(|v|) c vs with the slip velocity vs = r w - v.
/// c = 2 zeta / sqrt(sigma B C mu g) [s/m] damps a wheel's share of the vehicle mass on its
/// tire spring with the ratio zeta (the share m_i = Fz_i / g cancels).
inline constexpr double kLowSpeedDampingRatio = 1.5;
inline double low_speed_damping_s(double B, double C, double mu, double sigma_m,
                                  double g_mps2) noexcept {
  const double k = B * C * mu;
  return k > 0.0 ? 2.0 * kLowSpeedDampingRatio / std::sqrt(sigma_m * k * g_mps2) : 0.0;
}
/// C1 fade of the low-speed damping: 1 at standstill, 0 from |v| >= v_low on (smoothstep).
inline double low_speed_fade(double v_abs_mps, double v_low_mps) noexcept {
  if (!(v_abs_mps < v_low_mps)) return 0.0;
  const double x = v_abs_mps / v_low_mps;
  return 1.0 - x * x * (3.0 - 2.0 * x);
}

/// Slip in [0, kappa_peak] at which the steady force equals `fraction` (0..1) of the peak;
/// used to start wheels at steady state. Returns the peak slip when `fraction` >= 1.
double slip_for_force_fraction(const Surface& s, double fraction) noexcept;

}  // namespace difflock::plant
