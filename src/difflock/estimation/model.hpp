#pragma once
// The controller-side driveline model in transformed coordinates (thesis §2.4.3, DESIGN.md §2),
// shared by the tire-force estimator and the controllers. Design time only (dynamic sizes).
//
// For the 6x4 with n transformed states (n = 4 open: [avg, ia, iw_front, iw_rear];
// n = 3 with the IA locked: [avg, iw_front, iw_rear]):
//
//     d/dt ω̃ = B_t u + G_t F̃,     u = [T_e, T_b1, T_b2, T_b3, T_b4]  (N m),
//
// where ω̃ = T ω (rad/s), F̃ = T F (N) are the transformed wheel speeds and tire forces
// ((2.13), (3.19)), B_t = T B is n×5 (2.15a)/(2.16a) and G_t = T G T_F (n×n, T_F maps the
// kept transformed forces back to wheel forces). G_t is diagonal: −4r/(J_e^eqv + 4J_w) on
// the average and −r/J_w on every difference (the r that (2.15b)/(2.16b) omit is included).
// W (4×n) gives the wheel speeds from the transformed states (the C block of (3.26)).
// T_e is the torque at the transmission output in the engaged gear; J_e is the engine +
// transmission inertia referred to that shaft (DESIGN.md §2).

#include <Eigen/Dense>

namespace difflock::estimation {

/// Physical parameters the controller core needs at design time (filled by the simulator
/// from its truck description; the core never sees a plant type). SI units.
struct VehicleParams {
  double mass_kg = 26000.0;            ///< gross vehicle mass m
  double wheel_radius_m = 0.5;         ///< effective rolling radius r
  double J_e_kgm2 = 22.5;              ///< engine+transmission inertia at the transmission output
  double J_w_kgm2 = 50.0;              ///< wheel-end inertia per driven wheel
  double N_ia = 1.0;                   ///< inter-axle differential ratio
  double N_iw = 3.42;                  ///< inter-wheel differential ratio
  double gravity_mps2 = 9.81;          ///< g
  double brake_capacity_Nm = 20000.0;  ///< per wheel end
};

/// Number of actuator inputs (u_e, u_b1..u_b4) and driven wheels of the 6x4.
inline constexpr int kInputs = 5;
inline constexpr int kWheels = 4;
/// Transformed-state counts of the two configurations.
inline constexpr int kOpenStates = 4;
inline constexpr int kLockedStates = 3;
/// Indices of the open layout's ω̃ (and F̃) that the IA-locked layout keeps, in order: ω_ia
/// and F_ia drop out (ω_ia ≡ 0, F_ia unobservable (3.17)). One definition for the estimator,
/// the controllers and the ECU, which all map between the two layouts.
inline constexpr int kLockedKeep[kLockedStates] = {0, 2, 3};

/// One configuration of the transformed model (see the header comment).
struct TransformedModel {
  bool ia_locked = false;
  Eigen::MatrixXd B_t;  ///< n×5
  Eigen::MatrixXd G_t;  ///< n×n, acts on the transformed forces F̃
  Eigen::MatrixXd W;    ///< 4×n, wheel speeds from ω̃
  Eigen::MatrixXd T;    ///< n×4, ω̃ (and F̃) from wheel quantities
  int states() const { return static_cast<int>(B_t.rows()); }
};

/// The 6x4 transformed model in closed form ((2.15)/(2.16) with the factor r restored).
/// Throws std::invalid_argument for non-positive or non-finite parameters. Test oracle.
TransformedModel six_by_four_model(const VehicleParams& p, bool ia_locked);

/// The 6x4 transformed model derived from the driveline tree (driveline::derive_model on
/// ia(N_ia) -> iw_front(N_iw) -> wheels 1, 2; iw_rear(N_iw) -> wheels 3, 4) in the open or
/// IA-locked state: B_t = B̃, G_t = G̃ on transformed forces, W = T⁻¹. This is what the ECU
/// uses. Throws std::invalid_argument / difflock::InputError for bad parameters.
TransformedModel derived_six_by_four_model(const VehicleParams& p, bool ia_locked);

/// Checks a model's shapes and finiteness; throws std::invalid_argument naming the problem.
void validate_model(const TransformedModel& m);

}  // namespace difflock::estimation
