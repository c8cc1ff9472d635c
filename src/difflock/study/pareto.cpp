#include "difflock/study/pareto.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace difflock::study {

std::vector<std::size_t> pareto_front_2d(std::span<const double> x, std::span<const double> y,
                                         const std::vector<bool>& ok) {
  if (x.size() != y.size() || x.size() != ok.size()) {
    throw std::invalid_argument("pareto_front_2d: x, y and ok must have the same length");
  }
  std::vector<std::size_t> order;
  order.reserve(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (ok[i] && std::isfinite(x[i]) && std::isfinite(y[i])) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (x[a] != x[b]) return x[a] < x[b];
    if (y[a] != y[b]) return y[a] < y[b];
    return a < b;
  });

  // Sweep groups of equal x in ascending order. Within a group only the smallest y can
  // survive (same x, larger y is dominated); it survives iff it is strictly below every y
  // seen at strictly smaller x. All copies of the surviving (x, y) are kept.
  std::vector<std::size_t> front;
  double best_y = std::numeric_limits<double>::infinity();
  std::size_t g = 0;
  while (g < order.size()) {
    const double gx = x[order[g]];
    const double gy = y[order[g]];  // group minimum: the group is sorted by y
    std::size_t end = g;
    while (end < order.size() && x[order[end]] == gx)
      ++end;
    if (gy < best_y) {
      for (std::size_t j = g; j < end && y[order[j]] == gy; ++j)
        front.push_back(order[j]);
      best_y = gy;
    }
    g = end;
  }
  return front;
}

std::vector<std::size_t> pareto_front(std::span<const double> points, std::size_t k,
                                      const std::vector<bool>& ok) {
  if (k == 0 || points.size() != ok.size() * k) {
    throw std::invalid_argument("pareto_front: points must hold ok.size() rows of k > 0 metrics");
  }
  const std::size_t n = ok.size();
  auto row = [&](std::size_t i) { return points.subspan(i * k, k); };
  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = row(i);
    if (ok[i] && std::all_of(r.begin(), r.end(), [](double v) { return std::isfinite(v); })) {
      valid.push_back(i);
    }
  }
  auto dominates = [&](std::size_t a, std::size_t b) {
    bool strictly = false;
    for (std::size_t m = 0; m < k; ++m) {
      const double pa = points[a * k + m];
      const double pb = points[b * k + m];
      if (pa > pb) return false;
      if (pa < pb) strictly = true;
    }
    return strictly;
  };
  std::vector<std::size_t> front;
  for (std::size_t i : valid) {
    const bool dominated =
        std::any_of(valid.begin(), valid.end(), [&](std::size_t j) { return dominates(j, i); });
    if (!dominated) front.push_back(i);
  }
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    const auto ra = row(a);
    const auto rb = row(b);
    if (std::lexicographical_compare(ra.begin(), ra.end(), rb.begin(), rb.end())) return true;
    if (std::lexicographical_compare(rb.begin(), rb.end(), ra.begin(), ra.end())) return false;
    return a < b;
  });
  return front;
}

}  // namespace difflock::study
