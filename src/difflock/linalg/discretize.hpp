#pragma once
// Exact zero-order-hold discretization (thesis (3.55)) for design time.
//
// For ẋ = A x + B u with u held constant over each sample period Ts,
//     x[k+1] = Ad x[k] + Bd u[k],   Ad = e^{A Ts},   Bd = ∫₀^Ts e^{A s} ds · B,
// both read off one matrix exponential of the augmented (n+m)×(n+m) matrix
//     exp([[A, B], [0, 0]] · Ts) = [[Ad, Bd], [0, I]],
// which stays accurate for singular A (no A⁻¹ appears). The exponential is Eigen's
// scaling-and-squaring Padé method (unsupported/Eigen/MatrixFunctions, Higham 2005),
// accurate to a few units of rounding relative to ‖e^{M}‖ for the moderate ‖A‖·Ts of
// sampled-data design.

#include <Eigen/Core>

namespace difflock::linalg {

/// Discrete-time pair: Ad is n×n, Bd is n×m.
struct Discretized {
  Eigen::MatrixXd Ad;
  Eigen::MatrixXd Bd;
};

/// ZOH discretization of (A, B) with sample period Ts_s [s]. A is n×n (n ≥ 1), B is n×m
/// (m ≥ 0). Throws std::invalid_argument for mismatched dimensions, non-finite entries or
/// Ts_s not finite and > 0.
Discretized c2d(const Eigen::Ref<const Eigen::MatrixXd>& A,
                const Eigen::Ref<const Eigen::MatrixXd>& B, double Ts_s);

}  // namespace difflock::linalg
