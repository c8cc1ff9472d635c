#pragma once
// Box QP with a constant Hessian and a factorization kept across working-set changes, for
// the horizon controllers (control/mpc_act.hpp: N = 15 decision variables):
//
//     minimize   ½ xᵀ H x + fᵀ x      subject to   lower ≤ x ≤ upper,     x ∈ ℝᴺ, 1 ≤ N ≤ 32.
//
// Same method, statuses and result as box_qp.hpp's BoxQpSolver (primal active set, every
// iterate feasible, warm start from the previous working set, the natural KKT residual),
// with two differences that matter at horizon size:
//  - H is given once (set_hessian) and checked for positive definiteness once, not at
//    every solve; only f and the bounds change from tick to tick (a condensed MPC's
//    Hessian is constant, its linear term and the rate-limit box are not);
//  - the Cholesky factor L of the free block H_FF is kept between iterations and between
//    solves and modified, never recomputed, when the working set changes: a variable that
//    meets a bound is deleted from the factor (the trailing block gets a rank-one
//    update, O(k²)); a released variable is appended as a new last row (one forward
//    substitution, O(k²)). A solve whose working set equals the last one does no
//    factorization work at all. Only the first solve after set_hessian/reset factors from
//    scratch (O(k³)), and a rank-one step whose new pivot would not be positive (rounding
//    on a nearly singular H) falls back to that.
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

/// Work counters of a FactoredBoxQp since construction (for benchmarks and tests).
struct FactoredBoxQpStats {
  long long solves = 0;
  long long full_factorizations = 0;  ///< O(k³) factorizations from scratch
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
  explicit FactoredBoxQp(BoxQpOptions options = {}) noexcept : options_(options) {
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
    floor_ = options_.convexity_tolerance * max_diag;
    if (convex_) {
      k_ = N;
      for (int i = 0; i < N; ++i)
        fidx_[static_cast<std::size_t>(i)] = i;
      convex_ = factor_all(floor_);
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
    has_previous_ = false;
    result_ = BoxQpResult<N>{};
  }

  const BoxQpResult<N>& solve(const Vec& f, const Vec& lo, const Vec& up) noexcept {
    ++stats_.solves;
    BoxQpResult<N>& res = result_;
    Vec& x = res.x;
    res.iterations = 0;
    res.kkt_residual = std::numeric_limits<double>::infinity();
    const bool warm = has_previous_;
    bool ok = options_.max_iterations >= 1 && options_.tolerance >= 0.0 &&
              std::isfinite(options_.tolerance);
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
    while (res.iterations < options_.max_iterations) {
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

      int release = -1;
      double most_negative = 0.0;
      for (int i = 0; i < N; ++i) {
        const Side s = side_[static_cast<std::size_t>(i)];
        if (s != Side::lower && s != Side::upper) continue;
        if ((no_release >> i) & 1u) continue;
        double g = f(i);
        double mag = std::abs(f(i));
        for (int j = 0; j < N; ++j) {
          const double t = H_(i, j) * x(j);
          g += t;
          mag += std::abs(t);
        }
        if (!std::isfinite(g)) return fail(lo, up, BoxQpStatus::bad_input);
        const double lambda = s == Side::lower ? g : -g;
        if (lambda < -options_.tolerance * mag && lambda < most_negative) {
          most_negative = lambda;
          release = i;
        }
      }
      if (release < 0) {
        res.status = BoxQpStatus::optimal;
        break;
      }
      side_[static_cast<std::size_t>(release)] = Side::free;
      just_released = release;
      if (!append(release)) return fail(lo, up, BoxQpStatus::not_convex);
    }
    if (!x.allFinite()) return fail(lo, up, BoxQpStatus::bad_input);
    res.kkt_residual = residual(f, lo, up, x);
    has_previous_ = true;
    return res;
  }

  const BoxQpResult<N>& result() const noexcept { return result_; }
  const FactoredBoxQpStats& stats() const noexcept { return stats_; }
  bool convex() const noexcept { return convex_; }
  /// Variables free at the last solve's end (the size of the factored block).
  int free_count() const noexcept { return k_; }

 private:
  const BoxQpResult<N>& fail(const Vec& lo, const Vec& up, BoxQpStatus status) noexcept {
    detail::clamp_zero_into_box<N>(lo, up, result_.x);
    result_.status = status;
    result_.iterations = 0;
    side_.fill(Side::free);
    pos_.fill(-1);
    k_ = 0;
    factored_ = false;
    has_previous_ = false;
    return result_;
  }

  /// Cholesky of H(F, F) for the free order fidx_[0..k_) from scratch.
  bool factor_all(double floor) noexcept {
    ++stats_.full_factorizations;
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

  /// Brings the factor to the free set of side_: deletes and appends, or factors anew
  /// when there is no factor yet.
  bool sync_factor() noexcept {
    if (!factored_) {
      k_ = 0;
      pos_.fill(-1);
      for (int i = 0; i < N; ++i) {
        if (side_[static_cast<std::size_t>(i)] == Side::free) {
          pos_[static_cast<std::size_t>(i)] = k_;
          fidx_[static_cast<std::size_t>(k_++)] = i;
        }
      }
      factored_ = factor_all(0.0);
      return factored_;
    }
    for (int i = 0; i < N; ++i) {
      if (side_[static_cast<std::size_t>(i)] != Side::free &&
          pos_[static_cast<std::size_t>(i)] >= 0)
        remove(i);
    }
    for (int i = 0; i < N; ++i) {
      if (side_[static_cast<std::size_t>(i)] == Side::free && pos_[static_cast<std::size_t>(i)] < 0)
        if (!append(i)) return false;
    }
    return true;
  }

  /// Deletes free variable i from the factor: with L = [L11 0 0; l21ᵀ l22 0; L31 l32 L33]
  /// the factor without it is [L11 0; L31 L33'], L33' L33'ᵀ = L33 L33ᵀ + l32 l32ᵀ.
  void remove(int i) noexcept {
    ++stats_.deletions;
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
      const double r = std::hypot(ljj, t_(j));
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
  /// the new pivot is not positive. False when even that fails (H not convex).
  bool append(int i) noexcept {
    ++stats_.appends;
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

  double residual(const Vec& f, const Vec& lo, const Vec& up, const Vec& x) const noexcept {
    double r = 0.0;
    for (int i = 0; i < N; ++i) {
      double g = f(i);
      for (int j = 0; j < N; ++j)
        g += H_(i, j) * x(j);
      const double ri = std::abs(x(i) - detail::clamp_box(x(i) - g, lo(i), up(i)));
      r = ri > r ? ri : r;
    }
    return r;
  }

  BoxQpOptions options_;
  Mat H_ = Mat::Zero();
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
  bool has_previous_ = false;
  BoxQpResult<N> result_;
  FactoredBoxQpStats stats_;
};

}  // namespace difflock::linalg
