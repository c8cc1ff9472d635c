// Design-time cost of deriving the controller model (called on every lock-state change
// at set-up, never in the ECU step).
#include <benchmark/benchmark.h>

#include "difflock/driveline/analysis.hpp"
#include "difflock/driveline/model.hpp"

namespace dl = difflock::driveline;

static void BM_DeriveModel(benchmark::State& state, const char* layout) {
  const auto topo = dl::builtin_layout(layout);
  for (auto _ : state) {
    auto m = dl::derive_model(topo, {}, {});
    benchmark::DoNotOptimize(m.B.data());
  }
}
BENCHMARK_CAPTURE(BM_DeriveModel, 6x4, "6x4");
BENCHMARK_CAPTURE(BM_DeriveModel, 8x8, "8x8");

static void BM_CouplingCurve61(benchmark::State& state) {
  const auto topo = dl::builtin_layout("6x4");
  const auto k = dl::log_grid(1e-2, 1e3, 61);
  for (auto _ : state) {
    auto c = dl::coupling_curves(topo, k);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_CouplingCurve61);
