#include "difflock/linalg/discretize.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace difflock::linalg {

Discretized c2d(const Eigen::Ref<const Eigen::MatrixXd>& A,
                const Eigen::Ref<const Eigen::MatrixXd>& B, double Ts_s) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (n < 1 || A.cols() != n) {
    throw std::invalid_argument("c2d: A must be square and non-empty, got " +
                                std::to_string(A.rows()) + "x" + std::to_string(A.cols()));
  }
  if (B.rows() != n) {
    throw std::invalid_argument("c2d: B must have " + std::to_string(n) + " rows, got " +
                                std::to_string(B.rows()));
  }
  if (!(std::isfinite(Ts_s) && Ts_s > 0.0)) {
    throw std::invalid_argument("c2d: sample period Ts_s must be finite and > 0, got " +
                                std::to_string(Ts_s));
  }
  if (!A.allFinite() || !B.allFinite()) {
    throw std::invalid_argument("c2d: A and B must have finite entries");
  }
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * Ts_s;
  M.topRightCorner(n, m) = B * Ts_s;
  const Eigen::MatrixXd E = M.exp();
  return Discretized{E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

}  // namespace difflock::linalg
