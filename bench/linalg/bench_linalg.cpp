// linalg benchmarks. Report medians with
//   build/bench/linalg/bench_linalg --benchmark_repetitions=10
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "box_qp_problems.hpp"
#include "difflock/linalg/box_qp.hpp"
#include "difflock/linalg/care.hpp"

namespace {

using namespace difflock::linalg;
using namespace difflock::linalg::testing;

Eigen::MatrixXd to_matrix(const nlohmann::json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = static_cast<Eigen::Index>(j.at(0).size());
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k)
      m(i, k) = j.at(i).at(k).get<double>();
  return m;
}

// CARE on the CAREX examples: #3 (n = 4), #4 (n = 8), #5 (n = 9).
void BM_Care(benchmark::State& state, const std::string& name) {
  std::ifstream in(DIFFLOCK_SOURCE_DIR "/tests/linalg/data/care_reference.json");
  const auto data = nlohmann::json::parse(in);
  for (const auto& c : data.at("carex")) {
    if (c.at("name") != name) continue;
    const Eigen::MatrixXd A = to_matrix(c.at("A")), B = to_matrix(c.at("B")),
                          Q = to_matrix(c.at("Q")), R = to_matrix(c.at("R"));
    for (auto _ : state) {
      CareResult r = solve_care(A, B, Q, R);
      benchmark::DoNotOptimize(r.X.data());
      if (r.status != CareStatus::solved) state.SkipWithError(r.message.c_str());
    }
    return;
  }
  state.SkipWithError("case not found");
}
BENCHMARK_CAPTURE(BM_Care, n4_carex3, std::string("carex3"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Care, n8_carex4, std::string("carex4"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Care, n9_carex5, std::string("carex5"))->Unit(benchmark::kMicrosecond);

constexpr int kN = 5;
constexpr int kPool = 1024;

// Independent random problems (all kinds, cond 1..1e8), solved cold.
std::vector<BoxQpProblem<kN>> random_pool() {
  std::mt19937_64 rng(42);
  std::vector<BoxQpProblem<kN>> pool;
  for (int n = 0; n < kPool; ++n) {
    pool.push_back(random_problem<kN>(rng, static_cast<ProblemKind>(n % kProblemKinds),
                                      kConditions[(n / kProblemKinds) % 5]));
  }
  return pool;
}

// An MPC-like sequence: fixed H and box, the linear term drifts a little each tick.
std::vector<BoxQpProblem<kN>> drifting_sequence() {
  std::mt19937_64 rng(43);
  std::normal_distribution<double> normal(0.0, 1.0);
  BoxQpProblem<kN> p = random_problem<kN>(rng, ProblemKind::generic, 1e3);
  std::vector<BoxQpProblem<kN>> seq;
  for (int n = 0; n < kPool; ++n) {
    for (int i = 0; i < kN; ++i)
      p.f(i) += 0.05 * p.h_norm * normal(rng);
    seq.push_back(p);
  }
  return seq;
}

void BM_BoxQp5_Cold(benchmark::State& state) {
  const auto pool = random_pool();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& p = pool[k++ % pool.size()];
    auto r = solve_box_qp<kN>(p.H, p.f, p.lower, p.upper);
    benchmark::DoNotOptimize(r.x.data());
  }
}
BENCHMARK(BM_BoxQp5_Cold);

void BM_BoxQp5_ColdDrifting(benchmark::State& state) {
  const auto seq = drifting_sequence();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& p = seq[k++ % seq.size()];
    auto r = solve_box_qp<kN>(p.H, p.f, p.lower, p.upper);
    benchmark::DoNotOptimize(r.x.data());
  }
}
BENCHMARK(BM_BoxQp5_ColdDrifting);

void BM_BoxQp5_WarmDrifting(benchmark::State& state) {
  const auto seq = drifting_sequence();
  BoxQpSolver<kN> solver;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& p = seq[k++ % seq.size()];
    const auto& r = solver.solve(p.H, p.f, p.lower, p.upper);
    benchmark::DoNotOptimize(r.x.data());
  }
}
BENCHMARK(BM_BoxQp5_WarmDrifting);

void BM_BoxQp5_WarmRepeated(benchmark::State& state) {
  const auto pool = random_pool();
  const auto& p = pool[3];  // a vertex problem: 5 active bounds
  BoxQpSolver<kN> solver;
  for (auto _ : state) {
    const auto& r = solver.solve(p.H, p.f, p.lower, p.upper);
    benchmark::DoNotOptimize(r.x.data());
  }
}
BENCHMARK(BM_BoxQp5_WarmRepeated);

}  // namespace
