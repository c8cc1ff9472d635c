#pragma once
// Continuous-time algebraic Riccati equation (CARE) for design time: LQR gains (thesis
// (3.30), (3.47)) and the steady-state Kalman gain (3.6).
//
// solve_care finds the stabilizing solution X = Xᵀ of
//     Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0,      A n×n, B n×m, Q n×n symmetric, R m×m SPD,
// i.e. the one for which A − B R⁻¹ Bᵀ X is Hurwitz. It exists (and is unique) when (A, B)
// is stabilizable and the Hamiltonian below has no eigenvalue on the imaginary axis (for
// Q ⪰ 0: (Q, A) has no unobservable mode on the imaginary axis). Q may be indefinite.
//
// Method (Laub's Schur method, as in MATLAB/scipy/SLICOT): the Hamiltonian
//     M = [[A, −G], [−Q, −Aᵀ]],   G = B R⁻¹ Bᵀ (through the Cholesky factor of R),
// is balanced by a diagonal similarity (LAPACK dgebal, scaling only), reduced to real
// Schur form with the stable eigenvalues ordered first (dgees with a Re λ < 0 select),
// and X = U₂ U₁⁻¹ from the first n Schur vectors [U₁; U₂] (un-balanced). X is then
// symmetrized. Checks, each turning into a status with a message:
//   - bad_input: empty or mismatched dimensions, NaN/inf entries, Q or R not symmetric to
//     kCareSymmetryTolerance (relative), R not positive definite or numerically singular.
//   - no_stabilizing_solution: Hamiltonian eigenvalues on the imaginary axis (|Re λ| ≤
//     kCareImaginaryAxisTolerance·‖M‖₁), not exactly n stable eigenvalues, or U₁ singular
//     (reciprocal condition < kCareSingularRcond): (A, B) not stabilizable.
//   - ill_conditioned: X was computed but the relative residual exceeds
//     kCareResidualTolerance, cond(U₁) exceeds kCareMaxCondition, or A − G X is not
//     numerically Hurwitz. X is still returned for inspection; do not use it as a gain.
// The relative residual is ‖AᵀX + XA − XGX + Q‖_F / (‖Q‖_F + ‖AᵀX‖_F + ‖XA‖_F + ‖XGX‖_F)
// (the residual measured against the size of the terms that cancel), and
// condition_estimate is the 1-norm condition estimate of U₁ (LU-based), the amplification
// the final solve applies to the Schur vectors' rounding errors.
//
// Design-time code: allocates. solve_care never throws for bad input (it reports a
// status); lqr and kalman_gain throw std::runtime_error carrying the message unless solved.

#include <Eigen/Core>

#include <string>

namespace difflock::linalg {

/// Relative symmetry tolerance for Q and R: max|Q − Qᵀ| ≤ tol · max|Q| (then symmetrized).
inline constexpr double kCareSymmetryTolerance = 1e-10;
/// Hamiltonian eigenvalues with |Re λ| ≤ this · ‖M‖₁ (balanced) count as imaginary-axis ones.
/// A well-conditioned eigenvalue is computed to O(ε‖M‖), so an exact imaginary-axis one
/// lands inside 10ε‖M‖; genuinely stable modes close to the axis stay outside (CAREX #14's
/// closed loop has Re λ = −5e-13 with ‖M‖₁ ≈ 10, about 200 times this bound). Defective
/// axis eigenvalues perturb by O(√ε) and are caught by the U₁ and residual checks instead.
inline constexpr double kCareImaginaryAxisTolerance = 10.0 * 2.220446049250313e-16;
/// U₁ with a reciprocal condition estimate below this is treated as singular (no graph
/// subspace: no stabilizing solution). About 100 units of rounding.
inline constexpr double kCareSingularRcond = 100.0 * 2.220446049250313e-16;
/// Relative residual above which the solution is reported ill_conditioned: about √ε, i.e.
/// at least half of the digits are lost.
inline constexpr double kCareResidualTolerance = 1.5e-8;
/// cond(U₁) above which the solution is reported ill_conditioned: with ε ≈ 2.2e-16 fewer
/// than about four significant digits of X could be trusted.
inline constexpr double kCareMaxCondition = 1e12;

enum class CareStatus {
  solved,                   ///< X is the stabilizing solution; residual and condition fine
  no_stabilizing_solution,  ///< see the header comment; X is empty
  ill_conditioned,          ///< X computed but not trustworthy (residual / condition)
  bad_input,                ///< dimensions, non-finite entries, symmetry, R not SPD; X empty
};

struct CareResult {
  Eigen::MatrixXd X;  ///< n×n symmetric solution (empty unless computed)
  CareStatus status = CareStatus::bad_input;
  std::string message;              ///< one line: what happened, with the key numbers
  double residual = 0.0;            ///< relative residual (see header comment); NaN if none
  double condition_estimate = 0.0;  ///< cond₁(U₁) estimate; NaN if not computed
};

/// Stabilizing solution of Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0. Never throws for bad data.
CareResult solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::MatrixXd>& B,
                      const Eigen::Ref<const Eigen::MatrixXd>& Q,
                      const Eigen::Ref<const Eigen::MatrixXd>& R);

/// Continuous LQR gain K = R⁻¹ Bᵀ X (m×n) for u = −K x minimizing ∫ xᵀQx + uᵀRu dt.
/// Throws std::runtime_error("lqr: <CARE message>") unless the CARE is solved.
Eigen::MatrixXd lqr(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R);

/// Steady-state Kalman gain L = P Cᵀ Rn⁻¹ (n×p) for ẋ = A x + w, y = C x + v with process
/// noise intensity Qn (n×n) and measurement noise intensity Rn (p×p, SPD), where P solves
/// the dual CARE A P + P Aᵀ − P Cᵀ Rn⁻¹ C P + Qn = 0 (so A − L C is Hurwitz).
/// Throws std::runtime_error("kalman_gain: <CARE message>") unless the CARE is solved.
Eigen::MatrixXd kalman_gain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                            const Eigen::Ref<const Eigen::MatrixXd>& C,
                            const Eigen::Ref<const Eigen::MatrixXd>& Qn,
                            const Eigen::Ref<const Eigen::MatrixXd>& Rn);

/// The relative residual used by solve_care, for any candidate X (tests, diagnostics).
double care_relative_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                              const Eigen::Ref<const Eigen::MatrixXd>& B,
                              const Eigen::Ref<const Eigen::MatrixXd>& Q,
                              const Eigen::Ref<const Eigen::MatrixXd>& R,
                              const Eigen::Ref<const Eigen::MatrixXd>& X);

}  // namespace difflock::linalg
