#pragma once
// Pareto fronts of a sweep (thesis §5.5: "the lower-left boundary of each scatter").
//
// Both metrics of a pair are minimized. Point j dominates point i when it is no worse in
// every metric and strictly better in at least one. The front is the set of points that no
// other point dominates. Rules that make it well defined and deterministic:
//   - only points flagged `ok` (successful runs) take part: a failure never enters a front
//     and never dominates anything; a point with a NaN or infinite metric is treated the
//     same way (it has no place on a plot);
//   - exact duplicates do not dominate each other, so every copy of a front point is in
//     the front (no arbitrary choice of which copy to keep);
//   - the result lists indices into the input, sorted by the first metric ascending, then
//     the second, then the index: the same input always gives the same output.

#include <cstddef>
#include <span>
#include <vector>

namespace difflock::study {

/// Non-dominated indices for two minimized metrics x, y (same length as ok), O(n log n).
/// Sorted by (x, y, index) ascending, which is also the order to draw the front in.
/// Throws std::invalid_argument if the spans differ in length.
std::vector<std::size_t> pareto_front_2d(std::span<const double> x, std::span<const double> y,
                                         const std::vector<bool>& ok);

/// Non-dominated indices for k minimized metrics. `points` is row-major n x k
/// (points[i*k + m] is metric m of point i). O(n² k): fine for sweeps of thousands of
/// runs. Sorted lexicographically by the metrics, then by index.
/// Throws std::invalid_argument if points.size() != ok.size() * k or k == 0.
std::vector<std::size_t> pareto_front(std::span<const double> points, std::size_t k,
                                      const std::vector<bool>& ok);

}  // namespace difflock::study
