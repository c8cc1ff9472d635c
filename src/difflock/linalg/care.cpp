#include "difflock/linalg/care.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "difflock/linalg/spectrum.hpp"

// LAPACK (reference or any optimized build), Fortran calling convention as gfortran emits
// it: every argument by pointer, LOGICAL as int, hidden string lengths appended.
extern "C" {
using difflock_lapack_select2 = int (*)(const double*, const double*);
void dgees_(const char* jobvs, const char* sort, difflock_lapack_select2 select, const int* n,
            double* a, const int* lda, int* sdim, double* wr, double* wi, double* vs,
            const int* ldvs, double* work, const int* lwork, int* bwork, int* info,
            std::size_t jobvs_len, std::size_t sort_len);
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t job_len);
}

namespace difflock::linalg {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int select_stable(const double* wr, const double* /*wi*/) {
  return *wr < 0.0 ? 1 : 0;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string dims(const Eigen::Ref<const MatrixXd>& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

CareResult fail(CareStatus status, std::string message) {
  CareResult r;
  r.status = status;
  r.message = std::move(message);
  r.residual = kNaN;
  r.condition_estimate = kNaN;
  return r;
}

bool symmetric_enough(const MatrixXd& M) {
  const double scale = M.cwiseAbs().maxCoeff();
  return (M - M.transpose()).cwiseAbs().maxCoeff() <= kCareSymmetryTolerance * scale;
}

double residual_of(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& X) {
  const MatrixXd AtX = A.transpose() * X;
  const MatrixXd XA = X * A;
  const MatrixXd XGX = X * G * X;
  const double denom = Q.norm() + AtX.norm() + XA.norm() + XGX.norm();
  const double num = (AtX + XA - XGX + Q).norm();
  return denom > 0.0 ? num / denom : num;
}

// G = B R⁻¹ Bᵀ through R = L Lᵀ: G = (L⁻¹Bᵀ)ᵀ(L⁻¹Bᵀ), symmetric positive semidefinite by
// construction.
MatrixXd gain_matrix(const Eigen::LLT<MatrixXd>& llt, const MatrixXd& B) {
  const MatrixXd W = llt.matrixL().solve(B.transpose());
  return W.transpose() * W;
}

}  // namespace

double care_relative_residual(const Eigen::Ref<const MatrixXd>& A,
                              const Eigen::Ref<const MatrixXd>& B,
                              const Eigen::Ref<const MatrixXd>& Q,
                              const Eigen::Ref<const MatrixXd>& R,
                              const Eigen::Ref<const MatrixXd>& X) {
  const Eigen::LLT<MatrixXd> llt(R);
  return residual_of(A, gain_matrix(llt, B), Q, X);
}

CareResult solve_care(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                      const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (n < 1 || A.cols() != n) {
    return fail(CareStatus::bad_input, "A must be square and non-empty, got " + dims(A));
  }
  if (B.rows() != n || m < 1) {
    return fail(CareStatus::bad_input,
                "B must be " + std::to_string(n) + "xm with m >= 1, got " + dims(B));
  }
  if (Q.rows() != n || Q.cols() != n) {
    return fail(CareStatus::bad_input,
                "Q must be " + std::to_string(n) + "x" + std::to_string(n) + ", got " + dims(Q));
  }
  if (R.rows() != m || R.cols() != m) {
    return fail(CareStatus::bad_input,
                "R must be " + std::to_string(m) + "x" + std::to_string(m) + ", got " + dims(R));
  }
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite()) {
    return fail(CareStatus::bad_input, "A, B, Q and R must have finite entries");
  }
  if (!symmetric_enough(Q)) return fail(CareStatus::bad_input, "Q is not symmetric");
  if (!symmetric_enough(R)) return fail(CareStatus::bad_input, "R is not symmetric");
  const MatrixXd Qs = 0.5 * (Q + Q.transpose());
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  const Eigen::LLT<MatrixXd> llt(Rs);
  if (llt.info() != Eigen::Success) {
    return fail(CareStatus::bad_input, "R is not positive definite");
  }
  const double r_rcond = llt.rcond();
  if (!(r_rcond > std::numeric_limits<double>::epsilon())) {
    return fail(CareStatus::bad_input,
                "R is numerically singular (reciprocal condition " + fmt(r_rcond) + ")");
  }
  const MatrixXd Ad = A;
  const MatrixXd G = gain_matrix(llt, B);

  // Hamiltonian M = [[A, −G], [−Q, −Aᵀ]].
  const int nn = static_cast<int>(2 * n);
  MatrixXd M(nn, nn);
  M << Ad, -G, -Qs, -Ad.transpose();

  // Balance by scaling only (no permutation), so the Schur vectors map back by a diagonal.
  int ilo = 0, ihi = 0, info = 0;
  VectorXd scale(nn);
  dgebal_("S", &nn, M.data(), &nn, &ilo, &ihi, scale.data(), &info, 1);
  if (info != 0) {
    return fail(CareStatus::ill_conditioned, "LAPACK dgebal failed, info " + std::to_string(info));
  }
  const double m_norm = M.cwiseAbs().colwise().sum().maxCoeff();

  // Real Schur form, stable eigenvalues first.
  int sdim = 0;
  VectorXd wr(nn), wi(nn);
  MatrixXd Z(nn, nn);
  std::vector<int> bwork(static_cast<std::size_t>(nn));
  int lwork = -1;
  double work_query = 0.0;
  dgees_("V", "S", select_stable, &nn, M.data(), &nn, &sdim, wr.data(), wi.data(), Z.data(), &nn,
         &work_query, &lwork, bwork.data(), &info, 1, 1);
  lwork = static_cast<int>(work_query);
  std::vector<double> work(static_cast<std::size_t>(lwork > 1 ? lwork : 1));
  dgees_("V", "S", select_stable, &nn, M.data(), &nn, &sdim, wr.data(), wi.data(), Z.data(), &nn,
         work.data(), &lwork, bwork.data(), &info, 1, 1);
  if (info != 0 && info != nn + 2) {
    return fail(CareStatus::ill_conditioned,
                "LAPACK dgees failed (QR iteration did not converge or reordering failed), "
                "info " +
                    std::to_string(info));
  }
  double min_abs_re = std::numeric_limits<double>::infinity();
  for (int i = 0; i < nn; ++i)
    min_abs_re = std::min(min_abs_re, std::abs(wr(i)));
  if (min_abs_re <= kCareImaginaryAxisTolerance * m_norm) {
    return fail(CareStatus::no_stabilizing_solution,
                "the Hamiltonian has eigenvalues on the imaginary axis (|Re| = " + fmt(min_abs_re) +
                    "): (Q, A) has an unobservable or (A, B) an "
                    "uncontrollable mode on the imaginary axis");
  }
  if (sdim != n || info == nn + 2) {
    return fail(CareStatus::no_stabilizing_solution, "the Hamiltonian has " + std::to_string(sdim) +
                                                         " stable eigenvalues, not " +
                                                         std::to_string(n));
  }

  // Un-balance the stable invariant subspace: [U₁; U₂] = D Z(:, 0:n).
  MatrixXd U = scale.asDiagonal() * Z.leftCols(n);
  const MatrixXd U1t = U.topRows(n).transpose();
  const MatrixXd U2t = U.bottomRows(n).transpose();
  const Eigen::PartialPivLU<MatrixXd> lu(U1t);
  const double rcond = lu.rcond();
  if (!(rcond >= kCareSingularRcond)) {
    return fail(CareStatus::no_stabilizing_solution,
                "the stable invariant subspace has no graph form (U1 reciprocal condition " +
                    fmt(rcond) + "): (A, B) is not stabilizable");
  }
  // X U₁ = U₂  ⇔  U₁ᵀ Xᵀ = U₂ᵀ.
  MatrixXd X = lu.solve(U2t).transpose();
  X = 0.5 * (X + X.transpose()).eval();

  CareResult r;
  r.condition_estimate = 1.0 / rcond;
  r.residual = residual_of(Ad, G, Qs, X);
  r.X = std::move(X);

  // No spectrum (a non-finite X from an overflowing solve, or no QR convergence): NaN fails
  // the Hurwitz test below, so the result is reported, never thrown.
  Eigen::VectorXcd closed_loop;
  const double max_re = try_eigenvalues(Ad - G * r.X, closed_loop)
                            ? closed_loop.real().maxCoeff()
                            : std::numeric_limits<double>::quiet_NaN();
  const std::string numbers =
      "relative residual " + fmt(r.residual) + ", cond(U1) " + fmt(r.condition_estimate);
  if (!(r.residual <= kCareResidualTolerance)) {
    r.status = CareStatus::ill_conditioned;
    r.message = "ill-conditioned: residual too large (" + numbers + ")";
  } else if (!(r.condition_estimate <= kCareMaxCondition)) {
    r.status = CareStatus::ill_conditioned;
    r.message = "ill-conditioned: U1 nearly singular (" + numbers + ")";
  } else if (!(max_re < 0.0)) {
    r.status = CareStatus::ill_conditioned;
    r.message = "ill-conditioned: A - B R^-1 B' X is not numerically Hurwitz (max Re " +
                fmt(max_re) + ", " + numbers + ")";
  } else {
    r.status = CareStatus::solved;
    r.message = "solved (" + numbers + ")";
  }
  return r;
}

MatrixXd lqr(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
             const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R) {
  const CareResult c = solve_care(A, B, Q, R);
  if (c.status != CareStatus::solved) throw std::runtime_error("lqr: " + c.message);
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  return Rs.llt().solve(B.transpose() * c.X);
}

MatrixXd kalman_gain(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& C,
                     const Eigen::Ref<const MatrixXd>& Qn, const Eigen::Ref<const MatrixXd>& Rn) {
  const MatrixXd At = A.transpose();
  const MatrixXd Ct = C.transpose();
  const CareResult c = solve_care(At, Ct, Qn, Rn);
  if (c.status != CareStatus::solved) throw std::runtime_error("kalman_gain: " + c.message);
  const MatrixXd Rs = 0.5 * (Rn + Rn.transpose());
  // L = P Cᵀ Rn⁻¹ = (Rn⁻¹ C P)ᵀ, P symmetric.
  return Rs.llt().solve(C * c.X).transpose();
}

}  // namespace difflock::linalg
