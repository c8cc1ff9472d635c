// CARE, LQR and Kalman gains: closed forms, the CAREX benchmark examples of size <= 10,
// and scipy's solve_continuous_are on random problems (reference data written by
// gen_care_reference.py into data/care_reference.json).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "difflock/linalg/care.hpp"
#include "difflock/linalg/spectrum.hpp"

namespace {

using difflock::linalg::CareResult;
using difflock::linalg::CareStatus;
using difflock::linalg::kalman_gain;
using difflock::linalg::lqr;
using difflock::linalg::solve_care;
using Eigen::MatrixXd;

// Closed-form cases: a backward-stable Schur method leaves a relative residual of a modest
// multiple of the unit roundoff; 1e-13 (≈ 450 ε).
constexpr double kWellConditionedResidual = 1e-13;
// Reference cases: no worse than scipy's own solution of the same problem (its residual
// measured the same way by the generator) by more than a factor of 10, or within the
// closed-form bound, whichever is larger. Cases with an ill-conditioned R (CAREX #8,
// cond(R) ≈ 4e6) or badly scaled data (#13) have residuals well above ε for any method.
constexpr double kScipyResidualFactor = 10.0;
double residual_bound(const nlohmann::json& c) {
  return std::max(kWellConditionedResidual,
                  kScipyResidualFactor * c.at("scipy_residual").get<double>());
}
// Agreement with scipy (a different algorithm: QZ on the extended pencil) on random,
// well-conditioned problems, relative in the Frobenius norm.
constexpr double kScipyAgreement = 1e-9;

MatrixXd to_matrix(const nlohmann::json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = static_cast<Eigen::Index>(j.at(0).size());
  MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k)
      m(i, k) = j.at(i).at(k).get<double>();
  return m;
}

const nlohmann::json& reference() {
  static const nlohmann::json data = [] {
    std::ifstream in(DIFFLOCK_SOURCE_DIR "/tests/linalg/data/care_reference.json");
    if (!in) throw std::runtime_error("cannot open care_reference.json");
    return nlohmann::json::parse(in);
  }();
  return data;
}

double max_real_eig(const MatrixXd& M) {
  return difflock::linalg::spectral_abscissa(M);
}

double rel_diff(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

TEST(Care, DoubleIntegratorClosedForm) {
  const MatrixXd A{{0.0, 1.0}, {0.0, 0.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const CareResult r = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_EQ(r.status, CareStatus::solved) << r.message;
  const double s3 = std::sqrt(3.0);
  const MatrixXd X{{s3, 1.0}, {1.0, s3}};
  EXPECT_LE((r.X - X).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE(r.residual, kWellConditionedResidual);
  EXPECT_EQ(r.X, r.X.transpose());  // symmetrized exactly
}

TEST(Care, Sb02mdDocumentationExample) {
  // SLICOT SB02MD example: A = [[0,1],[0,0]], Q = diag(1,2), G = B R⁻¹ Bᵀ = diag(0,1).
  const MatrixXd A{{0.0, 1.0}, {0.0, 0.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const MatrixXd Q{{1.0, 0.0}, {0.0, 2.0}};
  const CareResult r = solve_care(A, B, Q, MatrixXd::Identity(1, 1));
  ASSERT_EQ(r.status, CareStatus::solved) << r.message;
  const MatrixXd X{{2.0, 1.0}, {1.0, 2.0}};
  EXPECT_LE((r.X - X).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Care, ScalarClosedForm) {
  // 2 a x − (b²/r) x² + q = 0, stabilizing root x = r (a + √(a² + b² q / r)) / b².
  for (const double a : {-3.0, -0.1, 0.0, 0.5, 4.0}) {
    const double b = 0.7, q = 2.0, rr = 0.3;
    const CareResult r = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                    MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, rr));
    ASSERT_EQ(r.status, CareStatus::solved) << r.message;
    const double x = rr * (a + std::sqrt(a * a + b * b * q / rr)) / (b * b);
    EXPECT_NEAR(r.X(0, 0), x, 1e-14 * x) << "a = " << a;
  }
}

TEST(Care, CarexBenchmarkExamples) {
  for (const auto& c : reference().at("carex")) {
    const std::string name = c.at("name");
    const MatrixXd A = to_matrix(c.at("A")), B = to_matrix(c.at("B")), Q = to_matrix(c.at("Q")),
                   R = to_matrix(c.at("R")), Xs = to_matrix(c.at("X"));
    const CareResult r = solve_care(A, B, Q, R);
    const bool wc = c.at("well_conditioned").get<bool>();
    static const char* const kNames[] = {"solved", "no_stabilizing_solution", "ill_conditioned",
                                         "bad_input"};
    std::printf(
        "%-8s n=%d  %-16s relative residual %.2e (scipy %.2e)  cond(U1) %.2e  "
        "|X - X_scipy|/|X_scipy| %.2e\n",
        name.c_str(), static_cast<int>(A.rows()), kNames[static_cast<int>(r.status)], r.residual,
        c.at("scipy_residual").get<double>(), r.condition_estimate,
        r.X.size() ? rel_diff(r.X, Xs) : std::numeric_limits<double>::quiet_NaN());
    RecordProperty(name + "_residual", std::to_string(r.residual));
    if (wc) {
      ASSERT_EQ(r.status, CareStatus::solved) << name << ": " << r.message;
      EXPECT_LE(r.residual, residual_bound(c)) << name;
      EXPECT_LT(max_real_eig(A - B * R.llt().solve(B.transpose() * r.X)), 0.0) << name;
    } else {
      // Ill-conditioned examples: any status is acceptable, but never a crash, and a
      // "solved" must meet the library's own residual tolerance.
      EXPECT_FALSE(r.message.empty()) << name;
      if (r.status == CareStatus::solved) {
        EXPECT_LE(r.residual, difflock::linalg::kCareResidualTolerance) << name;
      }
    }
  }
}

TEST(Care, AgreesWithScipyOnRandomProblems) {
  int count = 0;
  for (const auto& c : reference().at("random")) {
    const std::string name = c.at("name");
    const MatrixXd A = to_matrix(c.at("A")), B = to_matrix(c.at("B")), Q = to_matrix(c.at("Q")),
                   R = to_matrix(c.at("R")), Xs = to_matrix(c.at("X"));
    const CareResult r = solve_care(A, B, Q, R);
    ASSERT_EQ(r.status, CareStatus::solved) << name << ": " << r.message;
    EXPECT_LE(rel_diff(r.X, Xs), kScipyAgreement) << name;
    EXPECT_LE(r.residual, residual_bound(c)) << name;
    // lqr's gain is R⁻¹BᵀX of the same X and stabilizes A − BK.
    const MatrixXd K = lqr(A, B, Q, R);
    const MatrixXd Ks = R.llt().solve(B.transpose() * Xs);
    EXPECT_LE(rel_diff(K, Ks), kScipyAgreement) << name;
    EXPECT_LT(max_real_eig(A - B * K), 0.0) << name;
    ++count;
  }
  EXPECT_EQ(count, 40);
}

TEST(Care, KalmanGainAgreesWithScipyDual) {
  for (const auto& c : reference().at("kalman")) {
    const std::string name = c.at("name");
    const MatrixXd A = to_matrix(c.at("A")), C = to_matrix(c.at("C")), Qn = to_matrix(c.at("Qn")),
                   Rn = to_matrix(c.at("Rn")), Ls = to_matrix(c.at("L"));
    const MatrixXd L = kalman_gain(A, C, Qn, Rn);
    ASSERT_EQ(L.rows(), A.rows());
    ASSERT_EQ(L.cols(), C.rows());
    EXPECT_LE(rel_diff(L, Ls), kScipyAgreement) << name;
    EXPECT_LT(max_real_eig(A - L * C), 0.0) << name;
  }
}

TEST(Care, UnstabilizableGivesStatus) {
  // The unstable mode x₁ (eigenvalue +1) is not reached by B.
  const MatrixXd A{{1.0, 0.0}, {0.0, -1.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const CareResult r = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_EQ(r.status, CareStatus::no_stabilizing_solution) << r.message;
  EXPECT_FALSE(r.message.empty());
  EXPECT_THROW(lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)), std::runtime_error);
}

TEST(Care, ImaginaryAxisModeGivesStatus) {
  // Undamped oscillator that B does not reach and Q does not see: Hamiltonian eigenvalues ±i.
  const MatrixXd A{{0.0, 1.0, 0.0}, {-1.0, 0.0, 0.0}, {0.0, 0.0, -1.0}};
  const MatrixXd B{{0.0}, {0.0}, {1.0}};
  const MatrixXd Q = MatrixXd::Zero(3, 3);
  const CareResult r = solve_care(A, B, Q, MatrixXd::Identity(1, 1));
  EXPECT_EQ(r.status, CareStatus::no_stabilizing_solution) << r.message;
}

TEST(Care, BadInputGivesStatus) {
  const MatrixXd A{{0.0, 1.0}, {0.0, 0.0}};
  const MatrixXd B{{0.0}, {1.0}};
  const MatrixXd Q = MatrixXd::Identity(2, 2);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  EXPECT_EQ(solve_care(A, B, Q, -R).status, CareStatus::bad_input);  // negative definite
  const MatrixXd B2{{0.0, 1.0}, {1.0, 0.0}};
  const MatrixXd R_indef{{1.0, 0.0}, {0.0, -1.0}};
  const CareResult indef = solve_care(A, B2, Q, R_indef);
  EXPECT_EQ(indef.status, CareStatus::bad_input);
  EXPECT_NE(indef.message.find("positive definite"), std::string::npos) << indef.message;
  EXPECT_EQ(solve_care(A, B2, Q, MatrixXd::Zero(2, 2)).status, CareStatus::bad_input);
  EXPECT_EQ(solve_care(A, B, Q, MatrixXd::Identity(2, 2)).status, CareStatus::bad_input);
  EXPECT_EQ(solve_care(A, B.transpose(), Q, R).status, CareStatus::bad_input);
  EXPECT_EQ(solve_care(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(0, 0), R).status,
            CareStatus::bad_input);
  MatrixXd An = A;
  An(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_care(An, B, Q, R).status, CareStatus::bad_input);
  const MatrixXd Q_unsym{{1.0, 0.5}, {0.0, 1.0}};
  EXPECT_EQ(solve_care(A, B, Q_unsym, R).status, CareStatus::bad_input);
  EXPECT_THROW(kalman_gain(A, B.transpose(), Q, -R), std::runtime_error);
}

}  // namespace
