// Eigenvalues through LAPACK (linalg/spectrum.hpp) against closed forms:
//  - the n×n tridiagonal Toeplitz matrix tridiag(b, a, c): λ_k = a + 2√(bc)·cos(kπ/(n+1));
//  - a companion matrix: the roots of its polynomial, complex pairs included;
//  - a rotation-plus-decay block: λ = σ ± iω;
//  - a similarity transform keeps the spectrum.
// Tolerances are a few hundred ulps of the matrix norm (backward-stable QR iterations on
// well-conditioned eigenvalues).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <initializer_list>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "difflock/linalg/spectrum.hpp"

namespace dl = difflock::linalg;

namespace {

constexpr double kTol = 1e-12;

Eigen::MatrixXd toeplitz_tridiagonal(int n, double a, double b, double c) {
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    T(i, i) = a;
    if (i > 0) T(i, i - 1) = b;
    if (i + 1 < n) T(i, i + 1) = c;
  }
  return T;
}

std::vector<double> toeplitz_eigenvalues(int n, double a, double b, double c) {
  std::vector<double> l;
  for (int k = 1; k <= n; ++k)
    l.push_back(a + 2.0 * std::sqrt(b * c) * std::cos(k * std::numbers::pi / (n + 1)));
  std::sort(l.begin(), l.end());
  return l;
}

// Sorted by real part, then imaginary part, for comparing two spectra.
std::vector<std::complex<double>> sorted(const Eigen::VectorXcd& v) {
  std::vector<std::complex<double>> s(v.data(), v.data() + v.size());
  std::sort(s.begin(), s.end(), [](auto x, auto y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return s;
}

}  // namespace

TEST(Spectrum, SymmetricToeplitzMatchesTheClosedForm) {
  for (int n : {1, 2, 5, 9, 17}) {
    const Eigen::VectorXd w = dl::symmetric_eigenvalues(toeplitz_tridiagonal(n, 2.0, -1.0, -1.0));
    const std::vector<double> exact = toeplitz_eigenvalues(n, 2.0, -1.0, -1.0);
    ASSERT_EQ(w.size(), n);
    for (int k = 0; k < n; ++k)
      EXPECT_NEAR(w(k), exact[static_cast<std::size_t>(k)], kTol) << "n=" << n << " k=" << k;
  }
}

TEST(Spectrum, NonsymmetricToeplitzAndItsRadiusAndAbscissa) {
  // b·c > 0: real eigenvalues although the matrix is not symmetric.
  const int n = 7;
  const Eigen::MatrixXd T = toeplitz_tridiagonal(n, -3.0, 0.5, 2.0);
  const std::vector<double> exact = toeplitz_eigenvalues(n, -3.0, 0.5, 2.0);
  const auto got = sorted(dl::eigenvalues(T));
  for (int k = 0; k < n; ++k) {
    EXPECT_NEAR(got[static_cast<std::size_t>(k)].real(), exact[static_cast<std::size_t>(k)], 1e-10);
    EXPECT_NEAR(got[static_cast<std::size_t>(k)].imag(), 0.0, 1e-10);
  }
  EXPECT_NEAR(dl::spectral_abscissa(T), exact.back(), 1e-10);
  EXPECT_NEAR(dl::spectral_radius(T), std::max(std::abs(exact.front()), std::abs(exact.back())),
              1e-10);
}

TEST(Spectrum, CompanionMatrixGivesThePolynomialRoots) {
  // p(x) = (x − 2)(x + 0.5)(x² + 2x + 5): roots 2, −0.5, −1 ± 2i.
  const std::vector<std::complex<double>> roots{{2.0, 0.0}, {-0.5, 0.0}, {-1.0, 2.0}, {-1.0, -2.0}};
  std::vector<std::complex<double>> coeff{1.0};  // monic, highest power first
  for (const auto& r : roots) {
    std::vector<std::complex<double>> next(coeff.size() + 1, 0.0);
    for (std::size_t i = 0; i < coeff.size(); ++i) {
      next[i] += coeff[i];
      next[i + 1] -= r * coeff[i];
    }
    coeff = next;
  }
  const int n = static_cast<int>(roots.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j)
    C(0, j) = -coeff[static_cast<std::size_t>(j + 1)].real();
  for (int i = 1; i < n; ++i)
    C(i, i - 1) = 1.0;
  const auto got = sorted(dl::eigenvalues(C));
  const auto want = sorted(Eigen::Map<const Eigen::VectorXcd>(roots.data(), n));
  for (std::size_t k = 0; k < roots.size(); ++k) {
    EXPECT_NEAR(got[k].real(), want[k].real(), 1e-12) << k;
    EXPECT_NEAR(got[k].imag(), want[k].imag(), 1e-12) << k;
  }
  EXPECT_NEAR(dl::spectral_abscissa(C), 2.0, 1e-12);
  EXPECT_NEAR(dl::spectral_radius(C), std::sqrt(5.0), 1e-12);
}

TEST(Spectrum, SimilarityKeepsTheSpectrumOfADampedRotation) {
  const double sigma = -0.3, omega = 4.0;
  Eigen::MatrixXd A(3, 3);
  A << sigma, -omega, 0.0, omega, sigma, 0.0, 0.0, 0.0, -2.0;
  Eigen::MatrixXd S(3, 3);
  S << 1.0, 2.0, 0.5, -1.0, 0.3, 2.0, 0.7, -0.2, 1.0;
  const Eigen::MatrixXd B = S * A * S.inverse();
  for (const Eigen::MatrixXd* M : std::initializer_list<const Eigen::MatrixXd*>{&A, &B}) {
    const auto got = sorted(dl::eigenvalues(*M));
    EXPECT_NEAR(got[0].real(), -2.0, kTol * 10);
    EXPECT_NEAR(got[1].real(), sigma, kTol * 10);
    EXPECT_NEAR(got[1].imag(), -omega, kTol * 10);
    EXPECT_NEAR(got[2].imag(), omega, kTol * 10);
    EXPECT_NEAR(dl::spectral_radius(*M), std::hypot(sigma, omega), kTol * 10);
  }
}

TEST(Spectrum, BadMatricesThrow) {
  EXPECT_THROW(dl::eigenvalues(Eigen::MatrixXd(2, 3)), std::invalid_argument);
  EXPECT_THROW(dl::eigenvalues(Eigen::MatrixXd(0, 0)), std::invalid_argument);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Identity(2, 2);
  nan(0, 1) = std::nan("");
  EXPECT_THROW(dl::eigenvalues(nan), std::invalid_argument);
  EXPECT_THROW(dl::symmetric_eigenvalues(nan), std::invalid_argument);
  // The reporting variant: false and lambda untouched, or the same values as eigenvalues().
  Eigen::VectorXcd lambda = Eigen::VectorXcd::Constant(1, {7.0, 0.0});
  EXPECT_FALSE(dl::try_eigenvalues(nan, lambda));
  EXPECT_FALSE(dl::try_eigenvalues(Eigen::MatrixXd(2, 3), lambda));
  EXPECT_EQ(lambda.size(), 1);
  const Eigen::MatrixXd T = toeplitz_tridiagonal(5, 1.0, 0.5, 2.0);
  ASSERT_TRUE(dl::try_eigenvalues(T, lambda));
  EXPECT_EQ(lambda, dl::eigenvalues(T));
}
