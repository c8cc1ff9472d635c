#pragma once
// Random box-QP generators and the brute-force oracle shared by the box-QP tests and
// benchmark. Test code: allocates freely, never used by the library.

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace difflock::linalg::testing {

template <int N>
struct BoxQpProblem {
  Eigen::Matrix<double, N, N> H;
  Eigen::Matrix<double, N, 1> f, lower, upper;
  double cond = 1.0;           ///< condition number H was built with
  double h_norm = 1.0;         ///< spectral norm of H (its largest eigenvalue, by construction)
  bool known_optimum = false;  ///< vertex/degenerate kinds: built from KKT
  Eigen::Matrix<double, N, 1> x_known;  ///< that optimum
};

/// The kinds of problems the acceptance test asks for.
enum class ProblemKind { generic, equal_bounds, zero_gradient, vertex, degenerate, half_open };
inline constexpr int kProblemKinds = 6;

inline constexpr double kConditions[] = {1.0, 1e2, 1e4, 1e6, 1e8};

/// Symmetric positive definite H = Q diag(λ) Qᵀ with log-spaced λ from s to s·cond, Q a
/// random orthogonal matrix, s a random overall scale.
template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937_64& rng, double cond, double scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<double, N, N> G;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      G(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::Matrix<double, N, N>> qr(G);
  const Eigen::Matrix<double, N, N> Q = qr.householderQ();
  Eigen::Matrix<double, N, 1> lambda;
  for (int i = 0; i < N; ++i) {
    const double t = N == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(N - 1);
    lambda(i) = scale * std::pow(cond, t);
  }
  if (N == 1) lambda(0) = scale;
  Eigen::Matrix<double, N, N> H = Q * lambda.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

template <int N>
BoxQpProblem<N> random_problem(std::mt19937_64& rng, ProblemKind kind, double cond) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  BoxQpProblem<N> p;
  p.cond = cond;
  const double h_scale = std::pow(10.0, -2.0 + 4.0 * unit(rng));
  p.H = random_spd<N>(rng, cond, h_scale);
  p.h_norm = h_scale * cond;
  for (int i = 0; i < N; ++i) {
    p.lower(i) = -0.1 - 2.0 * unit(rng);
    p.upper(i) = 0.1 + 2.0 * unit(rng);
    p.f(i) = 3.0 * h_scale * std::sqrt(cond) * normal(rng);
  }
  switch (kind) {
    case ProblemKind::generic:
      break;
    case ProblemKind::equal_bounds:
      for (int i = 0; i < N; ++i) {
        if (unit(rng) < 0.4) p.lower(i) = p.upper(i) = 2.0 * unit(rng) - 1.0;
      }
      break;
    case ProblemKind::zero_gradient:
      p.f.setZero();
      for (int i = 0; i < N; ++i) {  // some boxes exclude 0, so the optimum is not 0
        if (unit(rng) < 0.3) p.lower(i) = 0.05 + unit(rng);
        if (p.upper(i) < p.lower(i)) p.upper(i) = p.lower(i) + unit(rng);
      }
      break;
    case ProblemKind::vertex:
    case ProblemKind::degenerate: {
      // Construct the optimum x* (and so f) from KKT: g = H x* + f with g_i = λ_i ≥ 0 at a
      // lower bound, −λ_i at an upper bound, 0 for free components. A vertex has every
      // component at a bound; the degenerate kind mixes free components and zero
      // multipliers on active bounds (no strict complementarity).
      Eigen::Matrix<double, N, 1> x, g;
      for (int i = 0; i < N; ++i) {
        const double r = unit(rng);
        const double lambda = (kind == ProblemKind::degenerate && unit(rng) < 0.5)
                                  ? 0.0
                                  : h_scale * (0.1 + 2.0 * unit(rng));
        if (kind == ProblemKind::degenerate && r < 0.3) {
          x(i) = p.lower(i) + (p.upper(i) - p.lower(i)) * unit(rng);
          g(i) = 0.0;
        } else if (r < 0.65) {
          x(i) = p.lower(i);
          g(i) = lambda;
        } else {
          x(i) = p.upper(i);
          g(i) = -lambda;
        }
      }
      p.f = g - p.H * x;
      p.known_optimum = true;
      p.x_known = x;
      break;
    }
    case ProblemKind::half_open:
      for (int i = 0; i < N; ++i) {
        const double r = unit(rng);
        if (r < 0.25)
          p.lower(i) = -inf;
        else if (r < 0.5)
          p.upper(i) = inf;
        else if (r < 0.6) {
          p.lower(i) = -inf;
          p.upper(i) = inf;
        }
        // shifted boxes: 0 outside
        if (r > 0.8) {
          const double shift = 3.0 * (unit(rng) - 0.5);
          p.lower(i) += shift;
          p.upper(i) += shift;
        }
      }
      break;
  }
  return p;
}

template <int N>
double objective(const BoxQpProblem<N>& p, const Eigen::Matrix<double, N, 1>& x) {
  return 0.5 * x.dot(p.H * x) + p.f.dot(x);
}

/// ‖x − clamp(x − (Hx + f))‖∞, the natural KKT residual.
template <int N>
double natural_residual(const BoxQpProblem<N>& p, const Eigen::Matrix<double, N, 1>& x) {
  const Eigen::Matrix<double, N, 1> g = p.H * x + p.f;
  double r = 0.0;
  for (int i = 0; i < N; ++i) {
    const double c = std::clamp(x(i) - g(i), p.lower(i), p.upper(i));
    r = std::max(r, std::abs(x(i) - c));
  }
  return r;
}

template <int N>
struct OracleResult {
  Eigen::Matrix<double, N, 1> x;
  double objective = std::numeric_limits<double>::infinity();
  double residual = std::numeric_limits<double>::infinity();  ///< natural KKT residual
  int feasible_sets = 0;
};

/// Brute force over all 3ᴺ active sets (free / at lower / at upper): for each, minimize over
/// the free variables with the others at their bounds (pivoted LDLᵀ, a different
/// factorization from the solver's Cholesky), project into the box, and keep the candidate
/// that satisfies the KKT conditions best (smallest natural residual). Every candidate is
/// feasible, and the set of the true minimizer reproduces it to rounding, so the result is
/// the global minimizer with no feasibility tolerance involved; the test also asserts its
/// residual is at rounding level.
template <int N>
OracleResult<N> brute_force(const BoxQpProblem<N>& p) {
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, N, N>;
  using BlockVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, N, 1>;
  OracleResult<N> best;
  int codes = 1;
  for (int i = 0; i < N; ++i)
    codes *= 3;
  for (int code = 0; code < codes; ++code) {
    int side[N];
    int c = code;
    bool valid = true;
    Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
    int free_idx[N];
    int k = 0;
    for (int i = 0; i < N; ++i) {
      side[i] = c % 3;
      c /= 3;
      if (p.lower(i) == p.upper(i) && side[i] != 1) valid = false;
      if (side[i] == 1 && !std::isfinite(p.lower(i))) valid = false;
      if (side[i] == 2 && !std::isfinite(p.upper(i))) valid = false;
      if (side[i] == 0) free_idx[k++] = i;
      if (side[i] == 1) x(i) = p.lower(i);
      if (side[i] == 2) x(i) = p.upper(i);
    }
    if (!valid) continue;
    if (k > 0) {
      Block Hff(k, k);
      BlockVec rhs(k);
      for (int a = 0; a < k; ++a) {
        double s = -p.f(free_idx[a]);
        for (int j = 0; j < N; ++j) {
          if (side[j] != 0) s -= p.H(free_idx[a], j) * x(j);
        }
        rhs(a) = s;
        for (int b = 0; b < k; ++b)
          Hff(a, b) = p.H(free_idx[a], free_idx[b]);
      }
      const BlockVec z = Hff.ldlt().solve(rhs);
      bool inside = true;
      for (int a = 0; a < k; ++a) {
        const int i = free_idx[a];
        if (z(a) < p.lower(i) || z(a) > p.upper(i)) inside = false;
        x(i) = std::clamp(z(a), p.lower(i), p.upper(i));
      }
      if (inside) ++best.feasible_sets;
    } else {
      ++best.feasible_sets;
    }
    // Select by the KKT (natural) residual, not by the objective: near a degenerate
    // optimum of a cond-1e8 problem, the rounding of J itself (≈ ε·|fᵀx|) exceeds the
    // objective differences that separate candidates, while the residual grows linearly
    // with the distance from the minimizer.
    const double res = natural_residual(p, x);
    if (res < best.residual) {
      best.residual = res;
      best.objective = objective(p, x);
      best.x = x;
    }
  }
  return best;
}

}  // namespace difflock::linalg::testing
