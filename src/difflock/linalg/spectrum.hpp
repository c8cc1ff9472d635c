#pragma once
// Eigenvalues for design-time checks and tests (closed-loop stability of a gain, stability of
// a discrete observer, conditioning of a covariance), computed by LAPACK: dgeev for a general
// real matrix, dsyev for a symmetric one. One compiled implementation serves the library and
// the tests, instead of an Eigen eigensolver instantiated in every translation unit.
//
// Design-time code: dynamic sizes, allocates. Throws std::invalid_argument for a non-square
// or empty matrix or a non-finite entry, std::runtime_error if LAPACK's QR iteration does not
// converge (info > 0).

#include <Eigen/Core>

namespace difflock::linalg {

/// The n eigenvalues of the n×n real matrix A, in LAPACK's order (complex pairs adjacent).
Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// As eigenvalues(), for callers that report instead of throwing (solve_care): false, with
/// `lambda` untouched, for an empty or non-square matrix, a non-finite entry or no
/// convergence.
bool try_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::VectorXcd& lambda);

/// max |λᵢ(A)|: below 1 for a Schur-stable (discrete-time stable) A.
double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// max Re λᵢ(A): below 0 for a Hurwitz (continuous-time stable) A.
double spectral_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// The eigenvalues of the symmetric n×n matrix S, ascending. Only the lower triangle is read.
Eigen::VectorXd symmetric_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& S);

}  // namespace difflock::linalg
