#pragma once
// Model analysis (thesis sections 2.5 and 3.2.2.1), computed from derived models.
//
// Coupling (2.17)-(2.19): how much a brake torque at wheel 1 moves the other wheels
// relative to wheel 1 itself, read from the derived B of the 6x4 (never from the closed
// forms, which the tests use as the oracle):
//   open_ratio         = B(w1, T_b2) / B(w1, T_b1)  = beta_O / gamma_O  (2.17), in (-1/3, 0)
//   locked_beta_ratio  = B(w1, T_b2) / B(w1, T_b1)  = beta_L / gamma_L  (2.19), IA locked
//   locked_delta_ratio = B(w1, T_b3) / B(w1, T_b1)  = delta / gamma_L   (2.19), IA locked
// as functions of k = J_e^eqv / J_w (2.18), J_e^eqv = J_e (N_IA N_IW)^2.
//
// Observability (3.11)-(3.17): the estimator with individual wheel speeds and tire forces
// as random walks, z = [omega; F], A_aug = [0 G; 0 0], C = [I 0]. The observability
// matrix stacks C A_aug^i for i = 0..2n-1 ((3.12); only i = 0, 1 are non-zero, (3.14)).
// Rank 8 for the open 6x4, 7 with the IA locked, null direction (3.17).

#include <Eigen/Dense>
#include <vector>

#include "difflock/driveline/model.hpp"

namespace difflock::driveline {

/// Relative rank tolerance (singular values below this times the largest count as zero).
inline constexpr double kRankTolerance = 1e-9;

struct CouplingPoint {
  double k = 0.0;
  double open_ratio = 0.0;
  double locked_beta_ratio = 0.0;
  double locked_delta_ratio = 0.0;
};

/// Coupling ratios of a 6x4-shaped tree (needs differentials "ia", "iw_front", "iw_rear";
/// throws InputError otherwise) at one k; J_w and r are taken from `base` and J_e set so
/// that J_e (N_IA N_IW)^2 = k J_w. k must be > 0.
CouplingPoint coupling_at(const Topology& topo, double k, const ModelParams& base = {});

/// `count` log-spaced k values from k_min to k_max (inclusive), count >= 2.
std::vector<double> log_grid(double k_min, double k_max, int count);

/// Coupling curves on a k grid (Fig. 2.10).
std::vector<CouplingPoint> coupling_curves(const Topology& topo, const std::vector<double>& k,
                                           const ModelParams& base = {});

struct Observability {
  Eigen::MatrixXd O;  ///< (2n * n) x 2n observability matrix (3.12)
  int rank = 0;
  Eigen::MatrixXd null_space;  ///< 2n x (2n - rank), unit columns (canonical_sign)
};

/// Observability of the individual-wheel-speed + force random-walk estimator (3.11).
Observability wheel_force_observability(const DrivelineModel& model);

/// `v` scaled to unit length, with the sign that makes its first entry of magnitude above
/// 1e-12 positive and entries below 1e-13 set to zero (so the null vector comes out as
/// (3.17) prints it).
Eigen::VectorXd canonical_sign(const Eigen::VectorXd& v);

/// Rank of a matrix with the relative tolerance kRankTolerance (SVD).
int numerical_rank(const Eigen::MatrixXd& a);

}  // namespace difflock::driveline
