#pragma once
// Fixed-size box-constrained convex QP for the run-time step (MPC (3.58)-(3.61), SMC
// (3.78)-(3.79)):
//
//     minimize   ½ xᵀ H x + fᵀ x      subject to   lower ≤ x ≤ upper,     x ∈ ℝᴺ, 1 ≤ N ≤ 8.
//
// Method: primal active-set. Every iterate is feasible; each iteration fixes the variables
// of the working set at their bounds, minimizes exactly over the free ones (Cholesky of the
// free block H_FF, N×N fixed storage), then either steps to that minimizer or stops at the
// first bound it meets (which joins the working set). At a working-set minimizer the bound
// multipliers are checked; the most negative one leaves the set. For a strictly convex H
// this terminates after finitely many iterations at the unique minimizer; a cap bounds the
// work anyway.
//
// Run-time contract: no heap allocation, no exceptions, no printing. Failures come back as
// BoxQpStatus; the returned x is always inside the box when the box itself is valid (also
// at the iteration cap and for a non-convex H), so a caller can apply it as a command.
//
// Only the symmetric part ½(H + Hᵀ) enters the objective, so that is what is used; an
// unsymmetric H is not an error. Bounds may be ±infinity (an unbounded side); lower_i ==
// upper_i fixes x_i. Bad input (NaN or infinity in H or f, NaN in a bound, lower_i >
// upper_i, lower_i = +inf, upper_i = -inf, options out of range) gives bad_input and
// x_i = clamp(0, lower_i, upper_i) for each index whose bounds are valid, 0 otherwise.
// Finite data whose products overflow the double range (a bound near DBL_MAX against an
// H of order one: the gradient H x + f is ±inf or NaN) are bad input too, with the same x:
// the solve detects the non-finite gradient or free-block minimizer and stops rather than
// returning NaN. With invariants enabled (common/invariant.hpp) every exit checks that x
// is finite and inside every valid box and that max_iterations is reported exactly when
// the cap was used up without reaching optimality.
//
// The reported kkt_residual is the absolute natural residual
//     ‖x − clamp(x − (H x + f), lower, upper)‖∞ ,
// which is zero exactly at the minimizer (it combines stationarity on the free variables
// with the multiplier signs on the active ones).

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "difflock/common/invariant.hpp"

namespace difflock::linalg {

/// Outcome of a box QP solve.
enum class BoxQpStatus {
  optimal,         ///< KKT conditions hold to the tolerance
  max_iterations,  ///< cap reached; x is feasible and the best iterate so far
  not_convex,      ///< H is not (numerically) positive definite; x = clamp(0) into the box
  bad_input,       ///< NaN/inf data, empty box or bad options; see the header comment
};

/// Default iteration cap. A primal active-set solve from cold needs at most a few times N
/// iterations on well-posed problems with N ≤ 8; this cap is only a guard.
inline constexpr int kBoxQpDefaultMaxIterations = 100;
/// Default relative multiplier tolerance: a working-set bound is released only when its
/// multiplier is below −tolerance·(|f_i| + Σ_j |H_ij x_j|), i.e. clearly negative compared
/// with the rounding error of the gradient component it is computed from (at most about
/// N·ε·(|f_i| + Σ_j |H_ij x_j|) ≈ 2e-15·(...) for N = 8).
inline constexpr double kBoxQpDefaultTolerance = 1e-13;
/// Default convexity threshold: H is reported not_convex when a pivot of its Cholesky
/// factorization is ≤ convexity_tolerance · max_i H_ii (indefinite, singular, or with a
/// condition number beyond roughly 1/convexity_tolerance).
inline constexpr double kBoxQpDefaultConvexityTolerance = 1e-13;

/// Solver settings. The defaults suit the controllers' QPs (N ≤ 8, cond(H) ≤ 1e8).
struct BoxQpOptions {
  int max_iterations = kBoxQpDefaultMaxIterations;  ///< ≥ 1; each is one free-block solve
  double tolerance = kBoxQpDefaultTolerance;        ///< relative multiplier tolerance, ≥ 0
  double convexity_tolerance = kBoxQpDefaultConvexityTolerance;  ///< see the constant, ≥ 0
};

/// Result of a solve. x has the dimension N of the problem.
template <int N>
struct BoxQpResult {
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  BoxQpStatus status = BoxQpStatus::bad_input;
  int iterations = 0;  ///< free-block solves performed (0 for bad_input / not_convex)
  double kkt_residual = std::numeric_limits<double>::infinity();  ///< see the header comment
};

namespace detail {

/// Where a variable sits in the working set.
enum class BoxSide : std::uint8_t { free, lower, upper, fixed };

template <int N>
struct BoxQpWorkspace {
  Eigen::Matrix<double, N, N> Hs;                  // symmetric part of H
  Eigen::Matrix<double, N, N, Eigen::RowMajor> L;  // Cholesky factor of the free block
  Eigen::Matrix<double, N, 1> z;                   // free-block minimizer
  Eigen::Matrix<double, N, 1> b;                   // right-hand side, then forward solve
  std::array<int, N> free_index{};
};

inline double clamp_box(double v, double lo, double up) noexcept {
  return v < lo ? lo : (v > up ? up : v);
}

/// The bounds of one variable form a usable box: no NaN, lo ≤ up, not both at one infinity.
inline bool box_valid(double lo, double up) noexcept {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return lo <= up && lo < inf && up > -inf;  // false for NaN
}

/// The fallback point of bad_input / not_convex: clamp(0) into each valid box, else 0.
template <int N>
void clamp_zero_into_box(const Eigen::Matrix<double, N, 1>& lo,
                         const Eigen::Matrix<double, N, 1>& up,
                         Eigen::Matrix<double, N, 1>& x) noexcept {
  for (int i = 0; i < N; ++i)
    x(i) = box_valid(lo(i), up(i)) ? clamp_box(0.0, lo(i), up(i)) : 0.0;
}

/// Exit invariant of every solve (a no-op unless invariants are enabled): x finite and
/// inside each valid box; the cap status exactly when the cap was used up.
template <int N>
void check_exit(const Eigen::Matrix<double, N, 1>& lo, const Eigen::Matrix<double, N, 1>& up,
                const BoxQpOptions& opt, const BoxQpResult<N>& res) noexcept {
#if DIFFLOCK_INVARIANTS_ENABLED
  for (int i = 0; i < N; ++i) {
    DIFFLOCK_INVARIANT(std::isfinite(res.x(i)));
    DIFFLOCK_INVARIANT(!box_valid(lo(i), up(i)) || (lo(i) <= res.x(i) && res.x(i) <= up(i)));
  }
  DIFFLOCK_INVARIANT(res.iterations >= 0);
  DIFFLOCK_INVARIANT(res.status != BoxQpStatus::max_iterations ||
                     res.iterations == opt.max_iterations);
  DIFFLOCK_INVARIANT(res.status != BoxQpStatus::optimal ||
                     (res.iterations >= 1 && res.iterations <= opt.max_iterations));
#else
  static_cast<void>(lo);
  static_cast<void>(up);
  static_cast<void>(opt);
  static_cast<void>(res);
#endif
}

/// Cholesky of the k×k block Hs(F, F) into ws.L; false when a pivot is not > floor.
template <int N>
bool factor_free_block(BoxQpWorkspace<N>& ws, int k, double floor) noexcept {
  for (int j = 0; j < k; ++j) {
    const int fj = ws.free_index[j];
    double d = ws.Hs(fj, fj);
    for (int m = 0; m < j; ++m)
      d -= ws.L(j, m) * ws.L(j, m);
    if (!(d > floor)) return false;
    const double ljj = std::sqrt(d);
    ws.L(j, j) = ljj;
    const double inv = 1.0 / ljj;
    for (int i = j + 1; i < k; ++i) {
      double s = ws.Hs(ws.free_index[i], fj);
      for (int m = 0; m < j; ++m)
        s -= ws.L(i, m) * ws.L(j, m);
      ws.L(i, j) = s * inv;
    }
  }
  return true;
}

/// Cholesky of all of Hs (the convexity test); false when a pivot is ≤ rel_tol·max diag.
template <int N>
bool is_positive_definite(BoxQpWorkspace<N>& ws, double rel_tol) noexcept {
  double max_diag = 0.0;
  for (int i = 0; i < N; ++i) {
    max_diag = ws.Hs(i, i) > max_diag ? ws.Hs(i, i) : max_diag;
    ws.free_index[i] = i;
  }
  if (!(max_diag > 0.0)) return false;
  return factor_free_block(ws, N, rel_tol * max_diag);
}

/// Minimizer over the free variables with the others held at x: H_FF z = −(f_F + H_FW x_W).
template <int N>
void solve_free_block(BoxQpWorkspace<N>& ws, int k, const std::array<BoxSide, N>& side,
                      const Eigen::Matrix<double, N, 1>& f,
                      const Eigen::Matrix<double, N, 1>& x) noexcept {
  for (int a = 0; a < k; ++a) {
    const int i = ws.free_index[a];
    double s = -f(i);
    for (int j = 0; j < N; ++j) {
      if (side[j] != BoxSide::free) s -= ws.Hs(i, j) * x(j);
    }
    ws.b(a) = s;
  }
  for (int a = 0; a < k; ++a) {  // L y = b
    double s = ws.b(a);
    for (int m = 0; m < a; ++m)
      s -= ws.L(a, m) * ws.b(m);
    ws.b(a) = s / ws.L(a, a);
  }
  for (int a = k - 1; a >= 0; --a) {  // Lᵀ z = y
    double s = ws.b(a);
    for (int m = a + 1; m < k; ++m)
      s -= ws.L(m, a) * ws.z(m);
    ws.z(a) = s / ws.L(a, a);
  }
}

/// The natural KKT residual ‖x − clamp(x − (Hs x + f), lower, upper)‖∞ for the symmetric
/// Hessian Hs (see the header comment). Shared by BoxQpSolver and FactoredBoxQp.
template <int N>
double natural_residual(const Eigen::Matrix<double, N, N>& Hs, const Eigen::Matrix<double, N, 1>& f,
                        const Eigen::Matrix<double, N, 1>& lo,
                        const Eigen::Matrix<double, N, 1>& up,
                        const Eigen::Matrix<double, N, 1>& x) noexcept {
  double r = 0.0;
  for (int i = 0; i < N; ++i) {
    double g = f(i);
    for (int j = 0; j < N; ++j)
      g += Hs(i, j) * x(j);
    const double ri = std::abs(x(i) - clamp_box(x(i) - g, lo(i), up(i)));
    r = ri > r ? ri : r;
  }
  return r;
}

/// What the multiplier test at a working-set minimizer found.
inline constexpr int kKktOptimal = -1;   ///< every active bound's multiplier is ≥ −tolerance
inline constexpr int kKktOverflow = -2;  ///< a gradient component is not finite

/// The multiplier test at a working-set minimizer x (shared by BoxQpSolver and
/// FactoredBoxQp): the index of the bound (lower or upper side) with the most negative
/// multiplier below −tolerance·(|f_i| + Σ_j |Hs_ij x_j|), skipping the indices set in
/// no_release; kKktOptimal when there is none, kKktOverflow on a non-finite gradient.
template <int N>
int most_negative_multiplier(const Eigen::Matrix<double, N, N>& Hs,
                             const Eigen::Matrix<double, N, 1>& f,
                             const Eigen::Matrix<double, N, 1>& x,
                             const std::array<BoxSide, N>& side, std::uint32_t no_release,
                             double tolerance) noexcept {
  int release = kKktOptimal;
  double most_negative = 0.0;
  for (int i = 0; i < N; ++i) {
    const BoxSide s = side[static_cast<std::size_t>(i)];
    if (s != BoxSide::lower && s != BoxSide::upper) continue;
    if ((no_release >> i) & 1u) continue;
    double g = f(i);
    double mag = std::abs(f(i));
    for (int j = 0; j < N; ++j) {
      const double t = Hs(i, j) * x(j);
      g += t;
      mag += std::abs(t);
    }
    if (!std::isfinite(g)) return kKktOverflow;
    const double lambda = s == BoxSide::lower ? g : -g;
    if (lambda < -tolerance * mag && lambda < most_negative) {
      most_negative = lambda;
      release = i;
    }
  }
  return release;
}

/// The solve shared by the cold function and the warm solver. On entry side/x_prev hold the
/// previous working set and solution when warm is true.
template <int N>
void box_qp_run(const Eigen::Matrix<double, N, N>& H, const Eigen::Matrix<double, N, 1>& f,
                const Eigen::Matrix<double, N, 1>& lo, const Eigen::Matrix<double, N, 1>& up,
                const BoxQpOptions& opt, bool warm, std::array<BoxSide, N>& side,
                BoxQpWorkspace<N>& ws, BoxQpResult<N>& res) noexcept {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, N, 1>& x = res.x;
  res.iterations = 0;
  res.kkt_residual = inf;
  // Overflow in the solve (finite data too large for double arithmetic): bad input.
  auto overflow = [&]() noexcept {
    clamp_zero_into_box<N>(lo, up, x);
    side.fill(BoxSide::free);
    res.status = BoxQpStatus::bad_input;
    check_exit<N>(lo, up, opt, res);
  };

  // Validation. Bounds: no NaN, lo ≤ up, not both at the same infinity.
  bool ok = opt.max_iterations >= 1 && opt.tolerance >= 0.0 && opt.convexity_tolerance >= 0.0 &&
            std::isfinite(opt.tolerance) && std::isfinite(opt.convexity_tolerance);
  for (int i = 0; i < N; ++i) {
    const bool box_ok = box_valid(lo(i), up(i));
    ok = ok && box_ok && std::isfinite(f(i));
    for (int j = 0; j < N; ++j)
      ok = ok && std::isfinite(H(i, j));
    if (!box_ok) {
      x(i) = 0.0;
    } else if (!warm || !std::isfinite(x(i))) {
      x(i) = clamp_box(0.0, lo(i), up(i));
    } else {
      x(i) = clamp_box(x(i), lo(i), up(i));  // warm: previous solution projected
    }
  }
  if (!ok) {
    clamp_zero_into_box<N>(lo, up, x);
    side.fill(BoxSide::free);
    res.status = BoxQpStatus::bad_input;
    check_exit<N>(lo, up, opt, res);
    return;
  }

  ws.Hs = 0.5 * (H + H.transpose());
  if (!is_positive_definite(ws, opt.convexity_tolerance)) {
    clamp_zero_into_box<N>(lo, up, x);
    side.fill(BoxSide::free);
    res.status = BoxQpStatus::not_convex;
    check_exit<N>(lo, up, opt, res);
    return;
  }

  // Initial working set: equal bounds are fixed; a warm start keeps the previous set where
  // the bound still exists; everything else starts free at the projected point.
  for (int i = 0; i < N; ++i) {
    if (lo(i) == up(i)) {
      side[i] = BoxSide::fixed;
      x(i) = lo(i);
    } else if (warm && side[i] == BoxSide::lower && std::isfinite(lo(i))) {
      x(i) = lo(i);
    } else if (warm && side[i] == BoxSide::upper && std::isfinite(up(i))) {
      x(i) = up(i);
    } else {
      side[i] = BoxSide::free;
    }
  }

  // Indices whose release was just undone by a zero-length step: within rounding their
  // multiplier is zero, so they stay put until the iterate moves (prevents cycling).
  std::uint32_t no_release = 0;
  int just_released = -1;
  res.status = BoxQpStatus::max_iterations;

  while (res.iterations < opt.max_iterations) {
    int k = 0;
    for (int i = 0; i < N; ++i) {
      if (side[i] == BoxSide::free) ws.free_index[k++] = i;
    }
    if (k > 0) {
      if (!factor_free_block(ws, k, 0.0)) {  // cannot happen for a PD H; guards rounding
        res.status = BoxQpStatus::not_convex;
        break;
      }
      solve_free_block<N>(ws, k, side, f, x);
      for (int a = 0; a < k; ++a) {
        if (!std::isfinite(ws.z(a))) return overflow();
      }
    }
    ++res.iterations;

    // Ratio test along z − x_F; the first bound met joins the working set.
    double alpha = 1.0;
    int block = -1;
    BoxSide block_side = BoxSide::free;
    for (int a = 0; a < k; ++a) {
      const int i = ws.free_index[a];
      const double d = ws.z(a) - x(i);
      if (d < 0.0 && ws.z(a) < lo(i)) {
        const double t = (lo(i) - x(i)) / d;
        if (t < alpha) {
          alpha = t;
          block = i;
          block_side = BoxSide::lower;
        }
      } else if (d > 0.0 && ws.z(a) > up(i)) {
        const double t = (up(i) - x(i)) / d;
        if (t < alpha) {
          alpha = t;
          block = i;
          block_side = BoxSide::upper;
        }
      }
    }
    if (block >= 0) {
      for (int a = 0; a < k; ++a) {
        const int i = ws.free_index[a];
        x(i) = clamp_box(x(i) + alpha * (ws.z(a) - x(i)), lo(i), up(i));
      }
      x(block) = block_side == BoxSide::lower ? lo(block) : up(block);
      side[block] = block_side;
      if (alpha > 0.0) {
        no_release = 0;
      } else if (block == just_released) {
        no_release |= 1u << block;
      }
      just_released = -1;
      continue;
    }
    for (int a = 0; a < k; ++a) {  // full step; the clamp only absorbs ratio-test rounding
      const int i = ws.free_index[a];
      x(i) = clamp_box(ws.z(a), lo(i), up(i));
    }
    no_release = 0;
    just_released = -1;

    // At the working-set minimizer: release the most negative multiplier, if any.
    const int release = most_negative_multiplier<N>(ws.Hs, f, x, side, no_release, opt.tolerance);
    if (release == kKktOverflow) return overflow();
    if (release == kKktOptimal) {
      res.status = BoxQpStatus::optimal;
      break;
    }
    side[release] = BoxSide::free;
    just_released = release;
  }
  // A release decided on the last allowed iteration leaves x at the previous minimizer,
  // which is feasible; the status stays max_iterations.
  if (!x.allFinite()) return overflow();  // a step z − x beyond the double range
  res.kkt_residual = natural_residual<N>(ws.Hs, f, lo, up, x);
  check_exit<N>(lo, up, opt, res);
}

}  // namespace detail

/// Cold solve of min ½xᵀHx + fᵀx s.t. lower ≤ x ≤ upper (all sizes N). Allocation-free,
/// noexcept. Starts from x = clamp(0) with every non-fixed variable free.
template <int N>
BoxQpResult<N> solve_box_qp(const Eigen::Matrix<double, N, N>& H,
                            const Eigen::Matrix<double, N, 1>& f,
                            const Eigen::Matrix<double, N, 1>& lower,
                            const Eigen::Matrix<double, N, 1>& upper,
                            const BoxQpOptions& options = {}) noexcept {
  static_assert(N >= 1 && N <= 8, "solve_box_qp is sized for 1 <= N <= 8");
  BoxQpResult<N> res;
  detail::BoxQpWorkspace<N> ws;
  std::array<detail::BoxSide, N> side;
  side.fill(detail::BoxSide::free);
  detail::box_qp_run<N>(H, f, lower, upper, options, false, side, ws, res);
  return res;
}

/// Warm-started solver for a sequence of related QPs (one per controller tick). Each solve
/// starts from the previous working set (which bounds were active) and the previous x
/// projected into the new box; with an unchanged active set that is one free-block solve.
/// The answer is the same as solve_box_qp's (the minimizer is unique); only the work
/// differs. Holds all storage inline: construct it at design time, call solve() at run time.
template <int N>
class BoxQpSolver {
  static_assert(N >= 1 && N <= 8, "BoxQpSolver is sized for 1 <= N <= 8");

 public:
  explicit BoxQpSolver(BoxQpOptions options = {}) noexcept : options_(options) {
    side_.fill(detail::BoxSide::free);
  }

  /// Solves and returns a reference to the stored result (valid until the next call).
  const BoxQpResult<N>& solve(const Eigen::Matrix<double, N, N>& H,
                              const Eigen::Matrix<double, N, 1>& f,
                              const Eigen::Matrix<double, N, 1>& lower,
                              const Eigen::Matrix<double, N, 1>& upper) noexcept {
    const bool warm = has_previous_;
    detail::box_qp_run<N>(H, f, lower, upper, options_, warm, side_, ws_, result_);
    has_previous_ =
        result_.status == BoxQpStatus::optimal || result_.status == BoxQpStatus::max_iterations;
    return result_;
  }

  /// Forgets the previous working set; the next solve is cold.
  void reset() noexcept {
    side_.fill(detail::BoxSide::free);
    has_previous_ = false;
    result_ = BoxQpResult<N>{};
  }

  const BoxQpResult<N>& result() const noexcept { return result_; }
  const BoxQpOptions& options() const noexcept { return options_; }

 private:
  BoxQpOptions options_;
  BoxQpResult<N> result_;
  detail::BoxQpWorkspace<N> ws_;
  std::array<detail::BoxSide, N> side_{};
  bool has_previous_ = false;
};

}  // namespace difflock::linalg
