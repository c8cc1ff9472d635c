#pragma once
// Controller-side driveline model (thesis sections 2.3-2.4, DESIGN.md section 2), derived
// for any tree and lock state from the kinematic constraints, never hand-typed.
//
// Physics. Ideal lossless differentials, massless intermediate shafts. Shaft inertias
// M = diag(J_e on the root, 0 on intermediate shafts, J_w on every wheel); external torques
// tau = T_e on the root and -(T_bi + r F_i) on wheel i (2.8a/d). The constraint reaction
// torques do no work, so with S an orthonormal basis of null(C) (topology.hpp) and
// omega = S z:   (S^T M S) z' = S^T tau,   omega' = S (S^T M S)^-1 S^T tau.
// S^T M S is invertible because every shaft speed is fixed by the wheel speeds.
// Restricting omega' to the wheel shafts gives, in wheel coordinates,
//     omega_w' = B u + G F,   u = [T_e, T_b1..T_bn] (N m),  F = [F_1..F_n] (N),
// B is n x (n+1) (1/(kg m^2)), G is n x n (m/(kg m^2)).  For the 6x4 this is (2.11)
// (all open) and (2.12) (IA locked); tests check both to 1e-12.
//
// Units of the engine channel: J_e is the engine + transmission inertia referred to the
// transmission output in the engaged gear (J_crank i_g^2) and T_e the torque at the
// transmission output, so J_e^eqv = J_e (product of the ratios to a wheel)^2 and
// k = J_e^eqv / J_w (2.18).
//
// Transformed coordinates (2.13), (3.19). One "average" state and one "difference" state
// per OPEN differential, in pre-order (locked differentials drop their state):
//   avg          = tree average of all wheel speeds: at each differential the mean of its
//                  two branch averages (the root speed divided by the total ratio; the
//                  arithmetic mean for the balanced 4x2, 6x4, 8x8; the 6x6 weights each
//                  steer wheel 1/4 and each tandem wheel 1/8),
//   <diff name>  = average of branch a minus average of branch b.
//   6x4 open:      [avg, ia, iw_front, iw_rear]  -> T is exactly (2.13),
//   6x4 IA locked: [avg, iw_front, iw_rear]      -> (2.13) without its second row.
// x = T omega_w,  x' = B_tilde u + G_tilde F,  B_tilde = T B,  G_tilde = T G  ((2.14)).
// The same T maps forces, F_tilde = T F (3.19), and x' = G_tilde_forces F_tilde with
// G_tilde_forces = T G T_inv. When every locked differential has as many wheels under
// each output (all locks of the 4x2, 6x4, 8x8; every 6x6 lock but the transfer case),
// T G = G_tilde_forces T holds exactly: the force components of locked differentials,
// like F_12-34 with the IA locked, move no state (force_transform_exact). With the 6x6
// transfer case locked (2 steer wheels against 4 tandem wheels) the dropped component has
// a net force and G_tilde_forces alone does not describe the dynamics; use G_tilde.
// T_inv (n x n_x) gives the wheel speeds from the states on the constraint subspace
// (omega_w = T_inv x, (3.26)); T T_inv = I, and T_inv T omega_w = omega_w for every
// wheel-speed vector the lock state allows.
// The transformed representation needs a rolling-consistent tree (every wheel has the same
// total ratio to the root, as every real truck and every built-in layout does); otherwise
// derive_model throws InputError.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "difflock/common/config.hpp"
#include "difflock/driveline/topology.hpp"

namespace difflock::driveline {

/// Physical parameters of the controller model (ratios come from the Topology).
struct ModelParams {
  /// Engine + transmission inertia at the transmission output, kg m^2. Default: the
  /// DESIGN.md 3.1 truck in gear 9: 5.2 kg m^2 * 2.08^2 = 22.49728 kg m^2 (k = 5.26).
  double J_e = kDefaultEngineInertiaGear9_kgm2;
  double J_w = 50.0;  ///< wheel-end inertia, kg m^2 (DESIGN.md 3.1)
  double r = 0.5;     ///< rolling radius, m (DESIGN.md 3.1)

  static constexpr double kDefaultEngineInertiaGear9_kgm2 = 5.2 * 2.08 * 2.08;
};

/// Reads [model] {J_e, J_w, r} (all > 0); absent keys keep `defaults`. Calls finish().
ModelParams params_from_config(const ConfigTable& model_table, const ModelParams& defaults = {});
void to_config(const ModelParams& params, toml::table& table);

/// The model of one topology in one lock state. Dimensions: n wheels, n_x = 1 + #open.
struct DrivelineModel {
  ModelParams params;
  LockSet locks;
  int n_wheels = 0;
  int n_states = 0;  ///< n_x

  Eigen::MatrixXd B;                   ///< n x (n+1): wheel accelerations per [T_e, T_b1..T_bn]
  Eigen::MatrixXd G;                   ///< n x n: wheel accelerations per tire force
  Eigen::MatrixXd T;                   ///< n_x x n: states from wheel speeds (also forces)
  Eigen::MatrixXd T_inv;               ///< n x n_x: wheel speeds from states
  Eigen::MatrixXd B_tilde;             ///< n_x x (n+1) = T B
  Eigen::MatrixXd G_tilde;             ///< n_x x n = T G (wheel-force columns)
  Eigen::MatrixXd G_tilde_forces;      ///< n_x x n_x = T G T_inv (transformed-force columns)
  Eigen::VectorXd engine_from_wheels;  ///< n: root speed = engine_from_wheels . omega_w
  bool force_transform_exact = true;   ///< T G == G_tilde_forces T (see above)
  /// "avg", then the names of the open differentials in pre-order.
  std::vector<std::string> state_names;
  /// Differential index of each state (-1 for "avg").
  std::vector<int> state_differential;
};

/// Relative tolerance for "equal total ratio to every wheel" (rolling consistency).
inline constexpr double kRatioConsistencyTolerance = 1e-9;

/// Derives the model. Throws InputError for J_e, J_w, r <= 0 or not finite, and for a tree
/// that is not rolling-consistent.
DrivelineModel derive_model(const Topology& topo, const LockSet& locks, const ModelParams& params);

/// Total ratio from the root to each wheel (root speed / wheel speed when all roll alike).
Eigen::VectorXd total_ratios(const Topology& topo);

}  // namespace difflock::driveline
