// Roads: the gravel profile of (4.1) has the statistics the formula predicts, is
// reproducible from its seed, and each axle reads the map at its own position.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "difflock/plant/actuators.hpp"
#include "difflock/plant/random.hpp"
#include "difflock/plant/road.hpp"
#include "difflock/plant/tire.hpp"

namespace difflock::plant {
namespace {

double phi(double x) {
  return std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
}
double Phi(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}

TEST(Random, NormalMomentsAndDeterminism) {
  Rng a(42), b(42);
  double s1 = 0.0, s2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    s1 += x;
    s2 += x * x;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));  // 5 standard errors
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
  // The first values are fixed forever (portable generator): guards against changes.
  Rng c(1);
  const std::uint64_t first = c.next_u64();
  Rng d(1);
  EXPECT_EQ(first, d.next_u64());
}

TEST(Gravel, StatisticsMatchTheClippedMovingMean) {
  // The moving mean of 10 iid N(0.2, 0.3^2) samples is N(0.2, (0.3/sqrt(10))^2); clipping at
  // 0 gives a rectified normal with mean m Phi(a) + s phi(a) and second moment
  // (m^2 + s^2) Phi(a) + m s phi(a), a = m / s.
  const double m = 0.20, s = 0.30 / std::sqrt(10.0), a = m / s;
  const double mean_expected = m * Phi(a) + s * phi(a);
  const double second = (m * m + s * s) * Phi(a) + m * s * phi(a);
  const double std_expected = std::sqrt(second - mean_expected * mean_expected);
  double s1 = 0.0, s2 = 0.0;
  long long n = 0, clipped = 0;
  const int seeds = 40;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto prof = gravel_profile(0.20, 0.30, 0.1, 300.0, 10, static_cast<std::uint64_t>(seed));
    ASSERT_EQ(prof.size(), 3001u);
    for (double x : prof) {
      ASSERT_GE(x, 0.0);
      clipped += x == 0.0 ? 1 : 0;
      s1 += x;
      s2 += x * x;
      ++n;
    }
  }
  const double mean = s1 / static_cast<double>(n);
  const double stdev = std::sqrt(s2 / static_cast<double>(n) - mean * mean);
  // Sampling error: the profile mean is the mean of the raw samples (each raw sample enters
  // 10 outputs with weight 1/10), so its standard error is 0.3 / sqrt(N); consecutive
  // outputs are correlated over 10 samples, so the std's standard error is about
  // s / sqrt(2 N / 10). Tolerances are 5 standard errors.
  const double se_mean = 0.30 / std::sqrt(static_cast<double>(n));
  const double se_std = s / std::sqrt(2.0 * static_cast<double>(n) / 10.0);
  EXPECT_NEAR(mean, mean_expected, 5.0 * se_mean);
  EXPECT_NEAR(stdev, std_expected, 5.0 * se_std);
  // P(clipped) = Phi(-a) ~ 1.8 %.
  EXPECT_NEAR(static_cast<double>(clipped) / static_cast<double>(n), Phi(-a), 0.006);
}

TEST(Gravel, SameSeedSameRoadDifferentSeedsDiffer) {
  RoadParams p;
  p.type = "gravel";
  const Road a(p), b(p);
  EXPECT_EQ(a.map(Track::left).mu, b.map(Track::left).mu);
  EXPECT_EQ(a.map(Track::right).mu, b.map(Track::right).mu);
  EXPECT_NE(a.map(Track::left).mu, a.map(Track::right).mu);  // independent by default
  p.gravel_single_profile = true;
  const Road c(p);
  EXPECT_EQ(c.map(Track::left).mu, c.map(Track::right).mu);
  EXPECT_EQ(c.map(Track::left).mu, a.map(Track::left).mu);
}

TEST(Gravel, LookupInterpolatesSamplesAndUsesTheSnowShape) {
  RoadParams p;
  p.type = "gravel";
  const Road road(p);
  const auto& mu = road.map(Track::left).mu;
  const double d0 = p.start_m;
  EXPECT_DOUBLE_EQ(road.at(d0 + 0.1 * 7, Track::left).mu, mu[7]);
  EXPECT_NEAR(road.at(d0 + 0.1 * 7.5, Track::left).mu, 0.5 * (mu[7] + mu[8]), 1e-12);
  const TrackPoint tp = road.at(d0 + 1.0, Track::right);
  EXPECT_EQ(tp.B, 5.0);
  EXPECT_EQ(tp.C, 2.0);
  EXPECT_TRUE(tp.loose);
  EXPECT_EQ(road.at(d0 - 0.01, Track::left).mu, 1.0);  // dry approach
  EXPECT_FALSE(road.at(d0 - 0.01, Track::left).loose);
}

TEST(SplitMu, LeftIceRightWetFromTheStart) {
  const Road road(RoadParams{});
  EXPECT_NEAR(road.grade_rad(), std::atan(0.1), 1e-15);
  EXPECT_EQ(road.at(19.99, Track::left).mu, 1.0);
  EXPECT_EQ(road.at(20.0, Track::left).mu, 0.1);
  EXPECT_EQ(road.at(20.0, Track::right).mu, 0.82);
  EXPECT_EQ(road.at(500.0, Track::right).B, 12.0);
}

TEST(Tire, MagicFormulaPeakAndSteadySlip) {
  Surface dry;
  ASSERT_TRUE(builtin_surface("dry", dry));
  const double k_peak = slip_for_force_fraction(dry, 1.0);
  EXPECT_NEAR(tire_force_N(dry, 1.0, 1000.0, k_peak), 1000.0, 1e-2);  // peak = mu Fz
  const double k = slip_for_force_fraction(dry, 0.3);
  EXPECT_NEAR(magic_formula_shape(dry.B, dry.C, dry.E, k), 0.3, 1e-12);
  EXPECT_LT(k, k_peak);
  EXPECT_DOUBLE_EQ(magic_formula_shape(4, 2, 1, -0.2), -magic_formula_shape(4, 2, 1, 0.2));
  EXPECT_DOUBLE_EQ(slip_ratio(10.0, 0.5, 0.0, 0.5), 10.0);  // regularized at standstill
}

/// The peak search and bisection as they were before the coarse-to-fine scan (all 4000
/// grid points, all 200 bisection steps).
double slip_for_force_fraction_full_scan(const Surface& s, double fraction) {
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

TEST(Tire, SteadySlipSearchEqualsTheFullScanExactly) {
  for (const char* name : kSurfaceNames) {
    Surface s;
    ASSERT_TRUE(builtin_surface(name, s));
    for (int i = 0; i <= 400; ++i) {
      const double fraction = i / 400.0 + (i % 7) * 1e-4;
      EXPECT_EQ(slip_for_force_fraction(s, fraction),
                slip_for_force_fraction_full_scan(s, fraction))
          << name << " fraction " << fraction;
    }
  }
}

TEST(Actuators, IdleSkipGivesTheFullUpdatesResult) {
  // From rest at zero, zero requests take the shortcut; the outputs of a later pulse must
  // equal a plain reference of the same model (ring buffer, lag, rate limit, clamp).
  const double h = 1e-3, lag = 0.03, rate = 2e5, hi = 2e4;
  DelayLagActuator a(h, 0.01, lag, rate, 0.0, hi);
  a.reset(0.0);
  const int delay = a.delay_steps();
  std::vector<double> line(static_cast<std::size_t>(delay + 1), 0.0);
  std::size_t head = 0;
  double y = 0.0;
  const double alpha = 1.0 - std::exp(-h / lag), max_change = rate * h;
  for (int k = 0; k < 400; ++k) {
    const double request = (k >= 50 && k < 120) || (k >= 300 && k < 310) ? 15000.0 : 0.0;
    line[head] = std::clamp(request, 0.0, hi);
    head = (head + 1) % line.size();
    const double change = std::clamp(alpha * (line[head] - y), -max_change, max_change);
    y = std::clamp(y + change, 0.0, hi);
    ASSERT_EQ(a.step(request), y) << "step " << k;
  }
}

}  // namespace
}  // namespace difflock::plant
