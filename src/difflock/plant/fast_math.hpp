#pragma once
// Inline elementary functions for the plant step (the Magic Formula needs two atan and one
// sin per wheel and step; libm's atan/sin are correctly rounded but cost a call, a rounding-
// mode save/restore and a slow path, ~40 % of the step time). Each one is a short exact
// reduction plus a truncated Taylor series whose remainder is bounded analytically, so the
// error is a few rounding errors; tests/plant/test_fast_math.cpp compares them with libm
// over dense sweeps (measured bounds are quoted there and below).
//
//   fast_atan(x):         relative error <= 4.5e-16 vs std::atan and vs the exact value
//                         (measured 4.4e-16 / 3.5e-16)
//   sin_c_atan(C, u):     absolute error <= 1e-15 vs the exact value (measured 3.5e-16 for
//                         C = 1.9, 3.8e-16 for C = 2.3; libm's sin(C atan u): 4.4e-16, 4.8e-16)
//   one_minus_exp_neg(x) = 1 - exp(-x): absolute error <= 2.3e-16 (measured 5.6e-17; it avoids
//                         the cancellation of 1 - std::exp(-x), relative 1.1e-16 / x)
//
// Non-finite or huge arguments fall back to libm.

#include <array>
#include <cmath>

namespace difflock::plant {

namespace fast_math_detail {
/// atan(j / 8), j = 0..8, correctly rounded (mpmath at 200 bits).
inline constexpr std::array<double, 9> kAtanEighths = {0.0,
                                                       0.12435499454676144,
                                                       0.24497866312686414,
                                                       0.35877067027057225,
                                                       0.4636476090008061,
                                                       0.5585993153435624,
                                                       0.6435011087932844,
                                                       0.7188299996216245,
                                                       0.7853981633974483};
inline constexpr double kPiHalf = 1.5707963267948966;        ///< pi/2 rounded
inline constexpr double kPiHalfLow = 6.123233995736766e-17;  ///< pi/2 - kPiHalf
inline constexpr double kHugeArgument = 1e150;               ///< beyond: libm
}  // namespace fast_math_detail

/// atan(x). Reduction: |x| > 1 uses atan|x| = pi/2 - atan(1/|x|); then z in [0, 1] is split
/// at the nearest c = j/8, atan z = atan c + atan t with t = (z - c) / (1 + z c), |t| <= 1/16.
/// The alternating series of atan t is cut after t^13/13: remainder <= t^15/15 <= 9.3e-19 |t|.
inline double fast_atan(double x) noexcept {
  namespace d = fast_math_detail;
  const double a = std::fabs(x);
  if (!(a <= d::kHugeArgument)) return std::atan(x);  // NaN, inf, huge
  const bool big = a > 1.0;
  const double z = big ? 1.0 / a : a;
  const int j = static_cast<int>(z * 8.0 + 0.5);
  const double c = 0.125 * j;
  const double t = (z - c) / (1.0 + z * c);
  const double t2 = t * t;
  const double p =
      -1.0 / 3.0 +
      t2 * (1.0 / 5.0 +
            t2 * (-1.0 / 7.0 + t2 * (1.0 / 9.0 + t2 * (-1.0 / 11.0 + t2 * (1.0 / 13.0)))));
  double r = d::kAtanEighths[static_cast<std::size_t>(j)] + (t + t * t2 * p);
  if (big) r = (d::kPiHalf - r) + d::kPiHalfLow;
  return std::copysign(r, x);
}

/// sin x and cos x for |x| <= 0.5 (Taylor to x^13 / x^14: remainders <= |x|^15/15! <=
/// 4.7e-17 |x| and x^16/16! <= 7.3e-19).
inline double sin_small(double x) noexcept {
  const double x2 = x * x;
  return x +
         x * x2 *
             (-1.0 / 6.0 +
              x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 +
                                        x2 * (1.0 / 362880.0 + x2 * (-1.0 / 39916800.0 +
                                                                     x2 * (1.0 / 6227020800.0))))));
}
inline double cos_small(double x) noexcept {
  const double x2 = x * x;
  return 1.0 +
         x2 * (-0.5 +
               x2 * (1.0 / 24.0 +
                     x2 * (-1.0 / 720.0 +
                           x2 * (1.0 / 40320.0 +
                                 x2 * (-1.0 / 3628800.0 +
                                       x2 * (1.0 / 479001600.0 + x2 * (-1.0 / 87178291200.0)))))));
}

/// sin(C atan(u)) with the exact identity sin(C th) = sin(2 th) cos((C-2) th) +
/// cos(2 th) sin((C-2) th), sin(2 th) = 2u/(1+u^2), cos(2 th) = (1-u^2)/(1+u^2): only the
/// small angle (C-2) th (|.| <= 0.47 for every built-in surface) needs a series. Outside
/// |(C-2) th| <= 0.5 or for huge u: libm.
inline double sin_c_atan(double C, double u) noexcept {
  const double th = fast_atan(u);
  const double x = (C - 2.0) * th;
  if (!(std::fabs(x) <= 0.5) || !(std::fabs(u) <= fast_math_detail::kHugeArgument)) {
    return std::sin(C * th);
  }
  const double u2 = u * u;
  const double q = 1.0 / (1.0 + u2);
  return 2.0 * u * q * cos_small(x) + (1.0 - u2) * q * sin_small(x);
}

/// 1 - exp(-x). For 0 <= x <= 1/16 the alternating series x - x^2/2 + ... - x^10/10! is
/// used (remainder <= x^11/11! <= 4.4e-21 x, no cancellation); otherwise 1 - std::exp(-x).
inline double one_minus_exp_neg(double x) noexcept {
  if (!(x >= 0.0 && x <= 0.0625)) return 1.0 - std::exp(-x);
  return x * (1.0 -
              x * (1.0 / 2.0 -
                   x * (1.0 / 6.0 -
                        x * (1.0 / 24.0 -
                             x * (1.0 / 120.0 -
                                  x * (1.0 / 720.0 -
                                       x * (1.0 / 5040.0 - x * (1.0 / 40320.0 -
                                                                x * (1.0 / 362880.0 -
                                                                     x * (1.0 / 3628800.0))))))))));
}

}  // namespace difflock::plant
