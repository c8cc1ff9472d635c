#pragma once
// Random box-QP generators and the brute-force oracle shared by the box-QP tests and
// benchmark. Test code: allocates freely, never used by the library.

#include <Eigen/Dense>

#include <algorithm>
#include <array>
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
/// random orthogonal matrix, s a random overall scale. Dynamic-size on purpose: with GCC 12
/// the fixed-size HouseholderQR and LDLᵀ instantiations for seven sizes cost minutes of
/// compile time; the oracle's speed does not matter.
inline Eigen::MatrixXd random_spd_dynamic(std::mt19937_64& rng, int n, double cond, double scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd G(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      G(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(G);
  const Eigen::MatrixXd Q = qr.householderQ();
  Eigen::VectorXd lambda(n);
  for (int i = 0; i < n; ++i) {
    const double t = n == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(n - 1);
    lambda(i) = scale * std::pow(cond, t);
  }
  const Eigen::MatrixXd H = Q * lambda.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937_64& rng, double cond, double scale) {
  return random_spd_dynamic(rng, N, cond, scale);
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
/// Sizes up to kMaxOracleSize share one instantiation (see random_spd_dynamic), and the
/// bounded dynamic sizes keep the 3ᴺ inner solves off the heap: under ASan a heap
/// allocation per candidate made the N = 6 case take minutes.
inline constexpr int kMaxOracleSize = 8;
using OracleMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxOracleSize, kMaxOracleSize>;
using OracleVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxOracleSize, 1>;

struct DynamicOracleResult {
  OracleVector x;
  double objective = std::numeric_limits<double>::infinity();
  double residual = std::numeric_limits<double>::infinity();
  int feasible_sets = 0;
};

inline DynamicOracleResult brute_force_dynamic(const OracleMatrix& H, const OracleVector& f,
                                               const OracleVector& lower,
                                               const OracleVector& upper) {
  const int n = static_cast<int>(f.size());
  const auto residual = [&](const OracleVector& x) {
    const OracleVector g = H * x + f;
    double r = 0.0;
    for (int i = 0; i < n; ++i) {
      const double c = std::clamp(x(i) - g(i), lower(i), upper(i));
      r = std::max(r, std::abs(x(i) - c));
    }
    return r;
  };
  DynamicOracleResult best;
  best.x = OracleVector::Zero(n);
  int codes = 1;
  for (int i = 0; i < n; ++i)
    codes *= 3;
  std::array<int, kMaxOracleSize> side{}, free_idx{};
  OracleVector x(n);
  for (int code = 0; code < codes; ++code) {
    int c = code;
    bool valid = true;
    x.setZero();
    int k = 0;
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      side[ui] = c % 3;
      c /= 3;
      if (lower(i) == upper(i) && side[ui] != 1) valid = false;
      if (side[ui] == 1 && !std::isfinite(lower(i))) valid = false;
      if (side[ui] == 2 && !std::isfinite(upper(i))) valid = false;
      if (side[ui] == 0) free_idx[static_cast<std::size_t>(k++)] = i;
      if (side[ui] == 1) x(i) = lower(i);
      if (side[ui] == 2) x(i) = upper(i);
    }
    if (!valid) continue;
    if (k > 0) {
      OracleMatrix Hff(k, k);
      OracleVector rhs(k);
      for (int a = 0; a < k; ++a) {
        const int ia = free_idx[static_cast<std::size_t>(a)];
        double s = -f(ia);
        for (int j = 0; j < n; ++j) {
          if (side[static_cast<std::size_t>(j)] != 0) s -= H(ia, j) * x(j);
        }
        rhs(a) = s;
        for (int b = 0; b < k; ++b)
          Hff(a, b) = H(ia, free_idx[static_cast<std::size_t>(b)]);
      }
      const OracleVector z = Hff.ldlt().solve(rhs);
      bool inside = true;
      for (int a = 0; a < k; ++a) {
        const int i = free_idx[static_cast<std::size_t>(a)];
        if (z(a) < lower(i) || z(a) > upper(i)) inside = false;
        x(i) = std::clamp(z(a), lower(i), upper(i));
      }
      if (inside) ++best.feasible_sets;
    } else {
      ++best.feasible_sets;
    }
    // Select by the KKT (natural) residual, not by the objective: near a degenerate
    // optimum of a cond-1e8 problem, the rounding of J itself (≈ ε·|fᵀx|) exceeds the
    // objective differences that separate candidates, while the residual grows linearly
    // with the distance from the minimizer.
    const double res = residual(x);
    if (res < best.residual) {
      best.residual = res;
      best.objective = 0.5 * x.dot(H * x) + f.dot(x);
      best.x = x;
    }
  }
  return best;
}

template <int N>
OracleResult<N> brute_force(const BoxQpProblem<N>& p) {
  static_assert(N <= kMaxOracleSize, "raise kMaxOracleSize");
  const DynamicOracleResult d = brute_force_dynamic(p.H, p.f, p.lower, p.upper);
  OracleResult<N> r;
  r.x = d.x;
  r.objective = d.objective;
  r.residual = d.residual;
  r.feasible_sets = d.feasible_sets;
  return r;
}

}  // namespace difflock::linalg::testing
