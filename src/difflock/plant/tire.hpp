#pragma once
// Longitudinal Magic Formula tire (DESIGN.md section 3.3, thesis 2.1.4).
//
//   F_x = mu_peak * F_z * sin(C * atan(B k - E (B k - atan(B k))))
//
// with the shape (B, C, E) of a surface and its peak friction mu_peak (the MathWorks
// "Tire-Road Interaction (Magic Formula)" typical values give D = mu_peak).
//
// Transient behaviour (Plant): the force is the Magic Formula evaluated on a transient
// slip k' (the contact-patch deflection divided by the relaxation length sigma) at the
// CURRENT peak friction and normal load, never a lagged force. k' obeys the first-order
// relaxation of the single contact point transient tyre model (Pacejka, Tire and Vehicle
// Dynamics, 3rd ed., section 7.2: sigma dk'/dt + |V_x| k' = -V_sx = r w - v), with |V_x|
// replaced by max(|v|, v_min) at low speed (the usual regularization that keeps the
// standstill mode bounded):
//
//   sigma dk'/dt + max(|v|, v_min) k' = r w - v,   sigma = C_Fk / C_x,
//
// where C_Fk = B C mu_peak F_z is the slip stiffness (the Magic Formula's slope at zero
// slip) and C_x the longitudinal carcass stiffness (TruckParams::
// tire_longitudinal_stiffness_Npm): the relaxation length is the slip stiffness over the
// carcass stiffness (Pacejka 7.2), so it shrinks with friction and load and the contact
// patch stays a spring of fixed stiffness C_x (on ice sigma is a few cm, on dry asphalt
// ~0.6 m). The plant integrates it over a step as for the step's mean speed, slip speed and
// relaxation length, k'+ = k_ss + exp(-h |V| / sigma) (k' - k_ss) with k_ss the regularized
// slip below and exp(-z) to third order in z, within [0, 1] (second order overall, stable for
// any sigma, exact in steady state; sigma -> 0 gives the steady-state slip at once), and
// since |sin(C atan(.))| <= 1,
// |F_x| <= mu_peak F_z at every step by construction. In steady state k' equals the
// regularized slip (r w - v) / max(|v|, v_min). Where the contact patch (length
// TruckParams::tire_contact_length_m) straddles the start of a road section, mu_peak, the
// slip stiffness and the force are the patch means of the two surfaces (the friction step
// is crossed over the patch length, not in one instant), and |F_x| <= (mean mu) F_z.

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
