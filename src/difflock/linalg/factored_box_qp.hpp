#pragma once
// Box QP with a constant Hessian and a factorization kept across working-set changes, for
// the horizon controllers (control/mpc_act.hpp: N = 15 decision variables):
//
//     minimize   ½ xᵀ H x + fᵀ x      subject to   lower ≤ x ≤ upper,     x ∈ ℝᴺ, 1 ≤ N ≤ 32.
//
// Same method, statuses and result as box_qp.hpp's BoxQpSolver (primal active set, every
// iterate feasible, warm start from the previous working set, the natural KKT residual;
// the multiplier test and the residual are box_qp.hpp's own, shared), with two differences
// that matter at horizon size:
//  - H is given once (set_hessian) and checked for positive definiteness once, not at
//    every solve; only f and the bounds change from tick to tick (a condensed MPC's
//    Hessian is constant, its linear term and the rate-limit box are not);
//  - the Cholesky factor L of the free block H_FF is kept between iterations and between
//    solves and modified, not recomputed, when the working set changes (FactorPolicy::
//    update, the default): a variable that meets a bound is deleted from the factor (the
//    trailing block gets a rank-one update L33' L33'ᵀ = L33 L33ᵀ + l32 l32ᵀ by plane
//    rotations, O(k²), backward stable: it only adds a positive semidefinite term); a
//    released variable is appended as a new last row (one forward substitution, O(k²)).
//    A solve whose working set equals the last one does no factorization work at all.
//    The factor is computed from scratch (O(k³)) only
//      * at the first solve after set_hessian/reset,
//      * when an appended pivot would not be positive (rounding on a nearly singular H),
//      * when the drift check fails: where the solver is about to declare optimal with a
//        factor that has been updated since it was computed or last checked, the free rows'
//        stationarity |(H x + f)_i| is compared with drift_tolerance · s_i,
//        s_i = |f_i| + √H_ii Σ_j √H_jj |x_j| (a bound on the rounding of a backward-stable
//        Cholesky solve of that row); above it the update has lost accuracy, the factor is
//        recomputed and the iteration goes on from the same point.
//    FactorPolicy::refactor computes the factor from scratch at every working-set change
//    instead: the same iterates up to rounding, kept as the reference the update is tested
//    and benchmarked against (tests/linalg/test_factored_box_qp.cpp, bench/linalg).
// Every solve reports its work (FactoredBoxQpResult::work: warm or cold, working-set
// changes, factor updates, refactors and why); stats() adds them up since construction.
//
// Run-time contract: fixed-size storage, no allocation, noexcept. set_hessian() reports a
// non-convex H by its return value (solve then returns not_convex with the clamped zero).

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "difflock/linalg/box_qp.hpp"

namespace difflock::linalg {

/// How the free block's factor follows working-set changes (see the header comment).
enum class FactorPolicy : std::uint8_t {
  update,    ///< rank-one deletions and appends; recomputed only on a failed check
  refactor,  ///< recomputed from scratch at every change (the reference)
};

/// Default drift tolerance: a free row's stationarity residual above
/// kFactoredBoxQpDriftTolerance · s_i (header comment) triggers a refactorization. A freshly
/// computed factor leaves at most about 2(N + 1)ε s_i ≈ 7e-15 s_i for N = 32 (the
/// right-hand side's rounding plus the Cholesky solve's backward error), so 1e-10 is four
/// orders of magnitude clear of rounding (no refactor is ever triggered by rounding alone),
/// while a factor that passes solves its block with a relative backward error below 1e-10,
/// the accuracy of a torque request to far better than 1 mN m.
inline constexpr double kFactoredBoxQpDriftTolerance = 1e-10;

/// Settings of a FactoredBoxQp.
struct FactoredBoxQpOptions {
  BoxQpOptions qp{};                                      ///< as BoxQpSolver's
  FactorPolicy policy = FactorPolicy::update;             ///< update (run time) or refactor
  double drift_tolerance = kFactoredBoxQpDriftTolerance;  ///< ≥ 0, finite; see the constant
};

/// The factorization work of one solve.
struct FactoredBoxQpWork {
  bool warm = false;            ///< started from the previous solve's working set
  int working_set_changes = 0;  ///< bounds added or released, the warm start's included
  int factor_updates = 0;       ///< rank-one deletions and row appends
  int refactors = 0;            ///< factorizations from scratch (any reason)
  int drift_refactors = 0;      ///< of those, triggered by the drift check
};

/// A solve's result: BoxQpResult plus its work.
template <int N>
struct FactoredBoxQpResult : BoxQpResult<N> {
  FactoredBoxQpWork work;
};

/// Work counters of a FactoredBoxQp since construction (for benchmarks and tests).
struct FactoredBoxQpStats {
  long long solves = 0;
  long long iterations = 0;           ///< free-block solves
  long long working_set_changes = 0;  ///< bounds added or released
  long long full_factorizations = 0;  ///< O(k³) factorizations from scratch (set_hessian's too)
  long long drift_refactors = 0;      ///< of those, after a failed drift check
  long long deletions = 0;            ///< variables deleted from the factor (rank-one update)
  long long appends = 0;              ///< variables appended to the factor
};

template <int N>
class FactoredBoxQp {
  static_assert(N >= 1 && N <= 32, "FactoredBoxQp is sized for 1 <= N <= 32");
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using Side = detail::BoxSide;

 public:
  explicit FactoredBoxQp(BoxQpOptions options = {}) noexcept
      : FactoredBoxQp(
            FactoredBoxQpOptions{options, FactorPolicy::update, kFactoredBoxQpDriftTolerance}) {}
  explicit FactoredBoxQp(const FactoredBoxQpOptions& options) noexcept : options_(options) {
    side_.fill(Side::free);
    pos_.fill(-1);
  }

  /// Sets the constant Hessian (its symmetric part is used) and forgets the working set.
  /// Returns false when H is not finite or not positive definite to
  /// options.convexity_tolerance (every later solve is then not_convex).
  bool set_hessian(const Mat& H) noexcept {
    H_ = 0.5 * (H + H.transpose());
    convex_ = H_.allFinite();
    double max_diag = 0.0;
    for (int i = 0; i < N; ++i)
      max_diag = H_(i, i) > max_diag ? H_(i, i) : max_diag;
    convex_ = convex_ && max_diag > 0.0;
    floor_ = options_.qp.convexity_tolerance * max_diag;
    if (convex_) {
      k_ = N;
      for (int i = 0; i < N; ++i)
        fidx_[static_cast<std::size_t>(i)] = i;
      convex_ = factor_all(floor_);
      for (int i = 0; i < N; ++i)
        sqrt_diag_(i) = std::sqrt(H_(i, i));  // > 0: a pivot of the check above
    }
    reset();
    return convex_;
  }

  /// Forgets the previous working set and factor; the next solve is cold.
  void reset() noexcept {
    side_.fill(Side::free);
    pos_.fill(-1);
    k_ = 0;
    factored_ = false;
    stale_ = false;
    has_previous_ = false;
    updated_since_factor_ = false;
    result_ = FactoredBoxQpResult<N>{};
  }

  /// Solves with the stored Hessian; returns the stored result (valid until the next call).
  const FactoredBoxQpResult<N>& solve(const Vec& f, const Vec& lo, const Vec& up) noexcept {
    ++stats_.solves;
    last_f_ = f;
    last_lower_ = lo;
    last_upper_ = up;
    FactoredBoxQpResult<N>& res = result_;
    Vec& x = res.x;
    res.iterations = 0;
    res.kkt_residual = std::numeric_limits<double>::infinity();
    res.work = FactoredBoxQpWork{};
    const bool warm = has_previous_;
    res.work.warm = warm;
    bool ok = options_.qp.max_iterations >= 1 && options_.qp.tolerance >= 0.0 &&
              std::isfinite(options_.qp.tolerance) && options_.drift_tolerance >= 0.0 &&
              std::isfinite(options_.drift_tolerance);
    for (int i = 0; i < N; ++i) {
      const bool box_ok = detail::box_valid(lo(i), up(i));
      ok = ok && box_ok && std::isfinite(f(i));
      if (!box_ok) {
        x(i) = 0.0;
      } else if (!warm || !std::isfinite(x(i))) {
        x(i) = detail::clamp_box(0.0, lo(i), up(i));
      } else {
        x(i) = detail::clamp_box(x(i), lo(i), up(i));
      }
    }
    if (!ok || !convex_) return fail(lo, up, ok ? BoxQpStatus::not_convex : BoxQpStatus::bad_input);

    for (int i = 0; i < N; ++i) {
      const auto s = static_cast<std::size_t>(i);
      if (lo(i) == up(i)) {
        side_[s] = Side::fixed;
        x(i) = lo(i);
      } else if (warm && side_[s] == Side::lower && std::isfinite(lo(i))) {
        x(i) = lo(i);
      } else if (warm && side_[s] == Side::upper && std::isfinite(up(i))) {
        x(i) = up(i);
      } else {
        side_[s] = Side::free;
      }
    }
    if (!sync_factor()) return fail(lo, up, BoxQpStatus::not_convex);

    std::uint32_t no_release = 0;
    int just_released = -1;
    res.status = BoxQpStatus::max_iterations;
    while (res.iterations < options_.qp.max_iterations) {
      if (stale_ && !refactor()) return fail(lo, up, BoxQpStatus::not_convex);
      solve_free(f, x);
      for (int a = 0; a < k_; ++a) {
        if (!std::isfinite(z_(a))) return fail(lo, up, BoxQpStatus::bad_input);
      }
      ++res.iterations;

      double alpha = 1.0;
      int block = -1;
      Side block_side = Side::free;
      for (int a = 0; a < k_; ++a) {
        const int i = fidx_[static_cast<std::size_t>(a)];
        const double d = z_(a) - x(i);
        if (d < 0.0 && z_(a) < lo(i)) {
          const double t = (lo(i) - x(i)) / d;
          if (t < alpha) {
            alpha = t;
            block = i;
            block_side = Side::lower;
          }
        } else if (d > 0.0 && z_(a) > up(i)) {
          const double t = (up(i) - x(i)) / d;
          if (t < alpha) {
            alpha = t;
            block = i;
            block_side = Side::upper;
          }
        }
      }
      if (block >= 0) {
        for (int a = 0; a < k_; ++a) {
          const int i = fidx_[static_cast<std::size_t>(a)];
          x(i) = detail::clamp_box(x(i) + alpha * (z_(a) - x(i)), lo(i), up(i));
        }
        x(block) = block_side == Side::lower ? lo(block) : up(block);
        side_[static_cast<std::size_t>(block)] = block_side;
        ++res.work.working_set_changes;
        remove(block);
        if (alpha > 0.0) {
          no_release = 0;
        } else if (block == just_released) {
          no_release |= 1u << block;
        }
        just_released = -1;
        continue;
      }
      for (int a = 0; a < k_; ++a) {
        const int i = fidx_[static_cast<std::size_t>(a)];
        x(i) = detail::clamp_box(z_(a), lo(i), up(i));
      }
      no_release = 0;
      just_released = -1;

      const int release =
          detail::most_negative_multiplier<N>(H_, f, x, side_, no_release, options_.qp.tolerance);
      if (release == detail::kKktOverflow) return fail(lo, up, BoxQpStatus::bad_input);
      if (release == detail::kKktOptimal) {
        if (updated_since_factor_) {
          if (drifted(f, x)) {  // re-solve with a fresh factor
            ++res.work.drift_refactors;
            ++stats_.drift_refactors;
            if (!refactor()) return fail(lo, up, BoxQpStatus::not_convex);
            continue;
          }
          // Verified: the factor's error E = L Lᵀ − H_FF does not change until the next
          // update, so later solves on this factor skip the O(kN) check.
          updated_since_factor_ = false;
        }
        res.status = BoxQpStatus::optimal;
        break;
      }
      side_[static_cast<std::size_t>(release)] = Side::free;
      ++res.work.working_set_changes;
      just_released = release;
      if (!append(release)) return fail(lo, up, BoxQpStatus::not_convex);
    }
    if (!x.allFinite()) return fail(lo, up, BoxQpStatus::bad_input);
    res.kkt_residual = detail::natural_residual<N>(H_, f, lo, up, x);
    has_previous_ = true;
    finish_stats();
    detail::check_exit<N>(lo, up, options_.qp, res);
    return res;
  }

  const FactoredBoxQpResult<N>& result() const noexcept { return result_; }
  const FactoredBoxQpStats& stats() const noexcept { return stats_; }
  /// The last solve's data (3N doubles kept so that a controller's QP sequence can be
  /// replayed offline: bench/control, diagnosis). H is hessian().
  const Vec& last_f() const noexcept { return last_f_; }
  const Vec& last_lower() const noexcept { return last_lower_; }
  const Vec& last_upper() const noexcept { return last_upper_; }
  /// The symmetric part of the Hessian given to set_hessian.
  const Mat& hessian() const noexcept { return H_; }
  const FactoredBoxQpOptions& options() const noexcept { return options_; }
  bool convex() const noexcept { return convex_; }
  /// Variables free at the last solve's end (the size of the factored block).
  int free_count() const noexcept { return k_; }

 private:
  const FactoredBoxQpResult<N>& fail(const Vec& lo, const Vec& up, BoxQpStatus status) noexcept {
    detail::clamp_zero_into_box<N>(lo, up, result_.x);
    result_.status = status;
    result_.iterations = 0;
    side_.fill(Side::free);
    pos_.fill(-1);
    k_ = 0;
    factored_ = false;
    stale_ = false;
    has_previous_ = false;
    finish_stats();
    detail::check_exit<N>(lo, up, options_.qp, result_);
    return result_;
  }

  void finish_stats() noexcept {
    stats_.iterations += result_.iterations;
    stats_.working_set_changes += result_.work.working_set_changes;
  }

  /// Cholesky of H(F, F) for the free order fidx_[0..k_) from scratch.
  bool factor_all(double floor) noexcept {
    ++stats_.full_factorizations;
    ++result_.work.refactors;
    updated_since_factor_ = false;
    stale_ = false;
    for (int j = 0; j < k_; ++j) {
      const int fj = fidx_[static_cast<std::size_t>(j)];
      double d = H_(fj, fj);
      for (int m = 0; m < j; ++m)
        d -= L_(j, m) * L_(j, m);
      if (!(d > floor)) return false;
      L_(j, j) = std::sqrt(d);
      const double inv = 1.0 / L_(j, j);
      for (int i = j + 1; i < k_; ++i) {
        double s = H_(fidx_[static_cast<std::size_t>(i)], fj);
        for (int m = 0; m < j; ++m)
          s -= L_(i, m) * L_(j, m);
        L_(i, j) = s * inv;
      }
    }
    return true;
  }

  /// Free order = index order of the free variables of side_ (the refactor policy's and a
  /// cold start's), then a factorization from scratch.
  bool refactor() noexcept {
    if (options_.policy == FactorPolicy::refactor || !factored_) {
      k_ = 0;
      pos_.fill(-1);
      for (int i = 0; i < N; ++i) {
        if (side_[static_cast<std::size_t>(i)] == Side::free) {
          pos_[static_cast<std::size_t>(i)] = k_;
          fidx_[static_cast<std::size_t>(k_++)] = i;
        }
      }
    }
    factored_ = factor_all(0.0);
    return factored_;
  }

  /// Brings the factor to the free set of side_ (the warm start's working set): deletes
  /// and appends, or factors anew when there is no factor yet.
  bool sync_factor() noexcept {
    if (!factored_) return refactor();
    for (int i = 0; i < N; ++i) {
      if (side_[static_cast<std::size_t>(i)] != Side::free &&
          pos_[static_cast<std::size_t>(i)] >= 0) {
        ++result_.work.working_set_changes;
        remove(i);
      }
    }
    for (int i = 0; i < N; ++i) {
      if (side_[static_cast<std::size_t>(i)] == Side::free &&
          pos_[static_cast<std::size_t>(i)] < 0) {
        ++result_.work.working_set_changes;
        if (!append(i)) return false;
      }
    }
    return true;
  }

  /// Deletes free variable i from the factor: with L = [L11 0 0; l21ᵀ l22 0; L31 l32 L33]
  /// the factor without it is [L11 0; L31 L33'], L33' L33'ᵀ = L33 L33ᵀ + l32 l32ᵀ.
  /// (Refactor policy: only marks the factor stale.)
  void remove(int i) noexcept {
    if (options_.policy == FactorPolicy::refactor) {
      pos_[static_cast<std::size_t>(i)] = -1;
      stale_ = true;
      return;
    }
    ++stats_.deletions;
    ++result_.work.factor_updates;
    updated_since_factor_ = true;
    const int p = pos_[static_cast<std::size_t>(i)];
    pos_[static_cast<std::size_t>(i)] = -1;
    const int m = k_ - 1 - p;
    for (int a = 0; a < m; ++a)
      t_(a) = L_(p + 1 + a, p);
    for (int r = p + 1; r < k_; ++r) {
      for (int c = 0; c < p; ++c)
        L_(r - 1, c) = L_(r, c);
      for (int c = p + 1; c <= r; ++c)
        L_(r - 1, c - 1) = L_(r, c);
      const int v = fidx_[static_cast<std::size_t>(r)];
      fidx_[static_cast<std::size_t>(r - 1)] = v;
      pos_[static_cast<std::size_t>(v)] = r - 1;
    }
    --k_;
    for (int j = 0; j < m; ++j) {  // rank-one update of the trailing m×m block
      const int jj = p + j;
      const double ljj = L_(jj, jj);
      // sqrt, not std::hypot (several times slower): the entries of a Cholesky factor of a
      // finite H are bounded by max √H_ii, far from overflow.
      const double r = std::sqrt(ljj * ljj + t_(j) * t_(j));
      const double c = r / ljj;
      const double s = t_(j) / ljj;
      L_(jj, jj) = r;
      for (int a = j + 1; a < m; ++a) {
        const int ii = p + a;
        L_(ii, jj) = (L_(ii, jj) + s * t_(a)) / c;
        t_(a) = c * t_(a) - s * L_(ii, jj);
      }
    }
  }

  /// Appends free variable i as the last row of the factor; refactors from scratch when
  /// the new pivot is not above the convexity floor. False when even that fails (H not
  /// convex). (Refactor policy: only marks the factor stale.)
  bool append(int i) noexcept {
    if (options_.policy == FactorPolicy::refactor) {
      pos_[static_cast<std::size_t>(i)] = N;  // free, not yet in the order
      stale_ = true;
      return true;
    }
    ++stats_.appends;
    ++result_.work.factor_updates;
    updated_since_factor_ = true;
    double d = H_(i, i);
    for (int j = 0; j < k_; ++j) {
      double s = H_(fidx_[static_cast<std::size_t>(j)], i);
      for (int m = 0; m < j; ++m)
        s -= L_(j, m) * L_(k_, m);
      L_(k_, j) = s / L_(j, j);
      d -= L_(k_, j) * L_(k_, j);
    }
    pos_[static_cast<std::size_t>(i)] = k_;
    fidx_[static_cast<std::size_t>(k_++)] = i;
    if (d > floor_) {
      L_(k_ - 1, k_ - 1) = std::sqrt(d);
      return true;
    }
    factored_ = factor_all(0.0);
    return factored_;
  }

  /// The drift check (header comment): a free row's stationarity residual above
  /// drift_tolerance · s_i at the working-set minimizer x.
  bool drifted(const Vec& f, const Vec& x) const noexcept {
    double sx = 0.0;
    for (int j = 0; j < N; ++j)
      sx += sqrt_diag_(j) * std::abs(x(j));
    for (int a = 0; a < k_; ++a) {
      const int i = fidx_[static_cast<std::size_t>(a)];
      double g = f(i);
      for (int j = 0; j < N; ++j)
        g += H_(i, j) * x(j);
      if (std::abs(g) > options_.drift_tolerance * (std::abs(f(i)) + sqrt_diag_(i) * sx))
        return true;
    }
    return false;
  }

  /// z = minimizer over the free variables with the others held at x.
  void solve_free(const Vec& f, const Vec& x) noexcept {
    for (int a = 0; a < k_; ++a) {
      const int i = fidx_[static_cast<std::size_t>(a)];
      double s = -f(i);
      for (int j = 0; j < N; ++j) {
        if (side_[static_cast<std::size_t>(j)] != Side::free) s -= H_(i, j) * x(j);
      }
      for (int m = 0; m < a; ++m)
        s -= L_(a, m) * z_(m);
      z_(a) = s / L_(a, a);
    }
    for (int a = k_ - 1; a >= 0; --a) {
      double s = z_(a);
      for (int m = a + 1; m < k_; ++m)
        s -= L_(m, a) * z_(m);
      z_(a) = s / L_(a, a);
    }
  }

  FactoredBoxQpOptions options_;
  Mat H_ = Mat::Zero();
  Vec sqrt_diag_ = Vec::Zero();
  Vec last_f_ = Vec::Zero(), last_lower_ = Vec::Zero(), last_upper_ = Vec::Zero();
  Eigen::Matrix<double, N, N, Eigen::RowMajor> L_ =
      Eigen::Matrix<double, N, N, Eigen::RowMajor>::Zero();
  Vec z_ = Vec::Zero();
  Vec t_ = Vec::Zero();
  std::array<int, N> fidx_{};
  std::array<int, N> pos_{};
  std::array<Side, N> side_{};
  int k_ = 0;
  double floor_ = 0.0;
  bool convex_ = false;
  bool factored_ = false;
  bool stale_ = false;  ///< refactor policy: the free set changed
  /// The factor was modified since it was computed or last passed the drift check.
  bool updated_since_factor_ = false;
  bool has_previous_ = false;
  FactoredBoxQpResult<N> result_;
  FactoredBoxQpStats stats_;
};

}  // namespace difflock::linalg
