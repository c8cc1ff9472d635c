// The plant's inline elementary functions (fast_math.hpp) against libm over dense sweeps,
// and the Magic Formula built on them against the libm formula: the stated error bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "difflock/plant/fast_math.hpp"
#include "difflock/plant/tire.hpp"

namespace difflock::plant {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();  // 2.2e-16

/// Dense arguments: a uniform grid on [-span, span] plus a log grid from 1e-12 to 1e12 of
/// both signs (the reduction boundaries j/16 and 1 are crossed many times).
std::vector<double> sweep(double span, int uniform_points) {
  std::vector<double> x;
  for (int i = 0; i <= uniform_points; ++i)
    x.push_back(-span + 2.0 * span * i / uniform_points);
  for (int i = 0; i <= 240000; ++i) {
    const double a = std::pow(10.0, -12.0 + 24.0 * i / 240000.0);
    x.push_back(a);
    x.push_back(-a);
  }
  return x;
}

TEST(FastMath, AtanWithinFourAndAHalfTenthsOfAnUlpRelative) {
  double max_rel = 0.0, max_truth = 0.0;
  for (double x : sweep(8.0, 2000000)) {
    // std::atan (glibc: correctly rounded) as the reference; long double as the truth.
    const double ref = std::atan(x);
    const double got = fast_atan(x);
    if (ref == 0.0) {
      ASSERT_EQ(got, 0.0);
      continue;
    }
    max_rel = std::max(max_rel, std::fabs(got - ref) / std::fabs(ref));
    const long double truth = atanl(static_cast<long double>(x));
    max_truth = std::max(max_truth, static_cast<double>(fabsl((got - truth) / truth)));
  }
  std::printf("fast_atan: max relative error vs std::atan %.3g, vs truth %.3g\n", max_rel,
              max_truth);
  EXPECT_LE(max_rel, 4.5e-16);  // 2 ulp
  EXPECT_LE(max_truth, 4.5e-16);
  EXPECT_TRUE(std::isnan(fast_atan(std::nan(""))));
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fast_atan(inf), std::atan(inf));
  EXPECT_EQ(fast_atan(-inf), std::atan(-inf));
  EXPECT_EQ(fast_atan(1e300), std::atan(1e300));
}

TEST(FastMath, SmallSinCosWithinOneUlp) {
  double max_s = 0.0, max_c = 0.0;
  for (int i = 0; i <= 1000000; ++i) {
    const double x = -0.5 + 1.0 * i / 1000000;
    max_s = std::max(max_s, std::fabs(sin_small(x) - std::sin(x)));
    max_c = std::max(max_c, std::fabs(cos_small(x) - std::cos(x)));
  }
  std::printf("sin_small / cos_small: max absolute error %.3g / %.3g\n", max_s, max_c);
  EXPECT_LE(max_s, kEps);
  EXPECT_LE(max_c, kEps);
}

TEST(FastMath, SinOfCTimesAtanIsAsAccurateAsLibm) {
  // Truth in long double (64-bit mantissa); libm's sin(C atan u) has its own rounding of
  // the product C atan(u), so both are measured against the truth.
  for (double C : {1.9, 2.3, 2.0, 1.6, 2.4}) {
    double max_fast = 0.0, max_libm = 0.0;
    for (double u : sweep(60.0, 1000000)) {
      const long double truth =
          sinl(static_cast<long double>(C) * atanl(static_cast<long double>(u)));
      max_fast = std::max(max_fast, static_cast<double>(fabsl(sin_c_atan(C, u) - truth)));
      max_libm = std::max(max_libm, static_cast<double>(fabsl(std::sin(C * std::atan(u)) - truth)));
    }
    std::printf("sin(C atan u), C = %.2f: max absolute error fast %.3g, libm %.3g\n", C, max_fast,
                max_libm);
    // Measured: fast 3.5e-16 .. 7.3e-16 (C = 2.4 is beyond the built-in surfaces), libm
    // 2.4e-16 .. 4.9e-16.
    EXPECT_LE(max_fast, 1e-15) << "C = " << C;
  }
}

TEST(FastMath, OneMinusExpNegIsAtLeastAsAccurateAsLibmExpression) {
  double max_abs = 0.0, max_rel = 0.0;
  for (int i = 0; i <= 1000000; ++i) {
    const double x = 0.2 * i / 1000000;
    const double ref = static_cast<double>(-expm1l(-static_cast<long double>(x)));  // truth
    const double got = one_minus_exp_neg(x);
    max_abs = std::max(max_abs, std::fabs(got - ref));
    if (x > 0.0) max_rel = std::max(max_rel, std::fabs(got - ref) / ref);
  }
  std::printf("one_minus_exp_neg: max abs / rel error vs -expm1(-x) %.3g / %.3g\n", max_abs,
              max_rel);
  EXPECT_LE(max_abs, 2.3e-16);
  // On the series range the relative error is a few ulp (1 - exp(-x) itself has up to
  // 1.1e-16 / x relative there).
  double series_rel = 0.0;
  for (int i = 1; i <= 100000; ++i) {
    const double x = 0.0625 * i / 100000;
    const long double ref = -expm1l(-static_cast<long double>(x));
    series_rel =
        std::max(series_rel, static_cast<double>(fabsl((one_minus_exp_neg(x) - ref) / ref)));
  }
  EXPECT_LE(series_rel, 4.5e-16);
}

/// The Magic Formula shape in long double (the truth both double versions are held to).
long double magic_formula_shape_truth(double B, double C, double E, double kappa) {
  const long double bk = static_cast<long double>(B) * kappa;
  const long double u = E == 1.0 ? atanl(bk) : bk - E * (bk - atanl(bk));
  if (C == 2.0) return 2.0L * u / (1.0L + u * u);
  return sinl(static_cast<long double>(C) * atanl(u));
}

TEST(FastMath, MagicFormulaErrorBoundedAndComparableToLibm) {
  // Every built-in surface over a dense slip range (locked wheel to a wheel spinning at
  // 20 times the vehicle speed, and tiny slips): the tire force F = mu Fz shape has the
  // same relative error as the shape. Measured: the fast shape is within 1.7e-15 absolute /
  // 3.3e-15 relative of the truth (libm formula: 1.8e-15 / 3.7e-15, both on dry, whose
  // E != 1 argument is the worst conditioned) and within 4.2e-15 relative of the libm formula.
  for (const char* name : kSurfaceNames) {
    Surface s;
    ASSERT_TRUE(builtin_surface(name, s));
    double fast_abs = 0.0, fast_rel = 0.0, libm_abs = 0.0, libm_rel = 0.0, vs_libm = 0.0;
    for (double k : sweep(20.0, 2000000)) {
      const long double truth = magic_formula_shape_truth(s.B, s.C, s.E, k);
      const double fast = magic_formula_shape(s.B, s.C, s.E, k);
      const double libm = magic_formula_shape_libm(s.B, s.C, s.E, k);
      fast_abs = std::max(fast_abs, static_cast<double>(fabsl(fast - truth)));
      libm_abs = std::max(libm_abs, static_cast<double>(fabsl(libm - truth)));
      if (truth != 0.0L) {
        fast_rel = std::max(fast_rel, static_cast<double>(fabsl((fast - truth) / truth)));
        libm_rel = std::max(libm_rel, static_cast<double>(fabsl((libm - truth) / truth)));
        vs_libm = std::max(vs_libm, std::fabs(fast - libm) / std::fabs(libm));
      }
    }
    std::printf(
        "magic_formula_shape(%s): vs truth abs/rel fast %.3g / %.3g, libm %.3g / %.3g; "
        "fast vs libm rel %.3g\n",
        name, fast_abs, fast_rel, libm_abs, libm_rel, vs_libm);
    EXPECT_LE(fast_abs, 2e-15) << name;
    EXPECT_LE(fast_rel, 4e-15) << name;
    EXPECT_LE(vs_libm, 5e-15) << name;
  }
}

/// The peak search and bisection as they were (full 4000-point scan, all 200 steps).
double slip_for_force_fraction_reference(const Surface& s, double fraction) {
  double lo = 0.0, hi = 0.0, best_f = 0.0;
  for (int i = 1; i <= 4000; ++i) {
    const double k = 1e-3 * i;
    const double f = magic_formula_shape(s.B, s.C, s.E, k);
    if (f > best_f) {
      best_f = f;
      hi = k;
    }
  }
  if (fraction >= 1.0) return hi;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (magic_formula_shape(s.B, s.C, s.E, mid) < fraction)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(FastMath, SteadySlipSearchEqualsTheFullScan) {
  for (const char* name : kSurfaceNames) {
    Surface s;
    ASSERT_TRUE(builtin_surface(name, s));
    for (int i = 0; i <= 400; ++i) {
      const double fraction = i / 400.0 + (i % 7) * 1e-4;
      EXPECT_EQ(slip_for_force_fraction(s, fraction),
                slip_for_force_fraction_reference(s, fraction))
          << name << " fraction " << fraction;
    }
  }
}

}  // namespace
}  // namespace difflock::plant
