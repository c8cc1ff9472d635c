#include "difflock/linalg/spectrum.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

extern "C" {
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda,
            double* wr, double* wi, double* vl, const int* ldvl, double* vr, const int* ldvr,
            double* work, const int* lwork, int* info, std::size_t jobvl_len,
            std::size_t jobvr_len);
void dsyev_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w,
            double* work, const int* lwork, int* info, std::size_t jobz_len, std::size_t uplo_len);
}

namespace difflock::linalg {

namespace {

// A column-major copy LAPACK may overwrite, after the checks every entry point shares.
Eigen::MatrixXd checked_copy(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* what) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw std::invalid_argument(std::string(what) + ": needs a non-empty square matrix, got " +
                                std::to_string(A.rows()) + "x" + std::to_string(A.cols()));
  }
  if (!A.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite entry");
  return A;
}

void check_info(int info, const char* routine) {
  if (info != 0) {
    throw std::runtime_error(std::string("LAPACK ") + routine + " failed, info " +
                             std::to_string(info));
  }
}

}  // namespace

namespace {

// dgeev, values only. Returns LAPACK's info (0 on success); `a` is overwritten.
int dgeev_values(Eigen::MatrixXd& a, Eigen::VectorXcd& lambda) {
  const int n = static_cast<int>(a.rows());
  Eigen::VectorXd wr(n), wi(n);
  double dummy = 0.0;
  const int one = 1;
  int info = 0;
  int lwork = -1;
  double work_query = 0.0;
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, &work_query,
         &lwork, &info, 1, 1);
  if (info != 0) return info;
  lwork = static_cast<int>(work_query);
  std::vector<double> work(static_cast<std::size_t>(lwork > 1 ? lwork : 1));
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, work.data(),
         &lwork, &info, 1, 1);
  if (info != 0) return info;
  lambda.resize(n);
  for (int i = 0; i < n; ++i)
    lambda(i) = {wr(i), wi(i)};
  return 0;
}

}  // namespace

Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  Eigen::MatrixXd a = checked_copy(A, "eigenvalues");
  Eigen::VectorXcd lambda;
  check_info(dgeev_values(a, lambda), "dgeev");
  return lambda;
}

bool try_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::VectorXcd& lambda) {
  if (A.rows() == 0 || A.rows() != A.cols() || !A.allFinite()) return false;
  Eigen::MatrixXd a = A;
  Eigen::VectorXcd out;
  if (dgeev_values(a, out) != 0) return false;
  lambda = std::move(out);
  return true;
}

double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  return eigenvalues(A).cwiseAbs().maxCoeff();
}

double spectral_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  return eigenvalues(A).real().maxCoeff();
}

Eigen::VectorXd symmetric_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& S) {
  Eigen::MatrixXd a = checked_copy(S, "symmetric_eigenvalues");
  const int n = static_cast<int>(a.rows());
  Eigen::VectorXd w(n);
  int info = 0;
  int lwork = -1;
  double work_query = 0.0;
  dsyev_("N", "L", &n, a.data(), &n, w.data(), &work_query, &lwork, &info, 1, 1);
  check_info(info, "dsyev (workspace query)");
  lwork = static_cast<int>(work_query);
  std::vector<double> work(static_cast<std::size_t>(lwork > 1 ? lwork : 1));
  dsyev_("N", "L", &n, a.data(), &n, w.data(), work.data(), &lwork, &info, 1, 1);
  check_info(info, "dsyev");
  return w;
}

}  // namespace difflock::linalg
