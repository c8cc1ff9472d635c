// Plant-only real-time factor on one core: one 1 ms step of the 6x4 on both thesis roads
// (driver request held, all differentials open, wheels spinning on the low-mu section).
//   cmake --build build --target bench_plant && taskset -c 1 build/bench/plant/bench_plant
// The "/iterations:20000" variants run a fixed number of steps for an instruction count
// (less noisy than time on a shared machine):
//   valgrind --tool=callgrind --toggle-collect='difflock::plant::Plant::step*'
//     build/bench/plant/bench_plant --benchmark_filter='SplitMu/iterations'
//   callgrind_annotate callgrind.out.<pid> | head   (instructions / 20000 = per step)
#include <benchmark/benchmark.h>

#include "difflock/plant/plant.hpp"

namespace {

using namespace difflock::plant;

void plant_step(benchmark::State& state, const char* road, int gear, double v, LockMask locks) {
  RoadParams rp;
  rp.type = road;
  PlantConfig cfg;
  cfg.gear = gear;
  Plant p(TruckParams{}, Road(rp), cfg);
  p.init_steady_state(v);
  PlantInput in;
  in.engine_request_Nm = p.steady_state_engine_torque_Nm() * 1.1;
  in.lock_request = locks;
  if (locks) p.force_locks(locks);
  const Plant start = p;
  long long n = 0;
  for (auto _ : state) {
    if (++n % 60000 == 0) p = start;  // stay within the first minute of road
    benchmark::DoNotOptimize(p.step(in));
  }
  state.counters["RTF"] = benchmark::Counter(static_cast<double>(state.iterations()) * cfg.h_s,
                                             benchmark::Counter::kIsRate);
}

void BM_PlantStep_SplitMu(benchmark::State& s) {
  plant_step(s, "split_mu", 9, 40 / 3.6, 0);
}
void BM_PlantStep_Gravel(benchmark::State& s) {
  plant_step(s, "gravel", 6, 15 / 3.6, 0);
}
void BM_PlantStep_SplitMu_Locked(benchmark::State& s) {
  plant_step(s, "split_mu", 9, 40 / 3.6, 7);
}
BENCHMARK(BM_PlantStep_SplitMu);
BENCHMARK(BM_PlantStep_Gravel);
BENCHMARK(BM_PlantStep_SplitMu_Locked);
constexpr benchmark::IterationCount kCountedSteps = 20000;
BENCHMARK(BM_PlantStep_SplitMu)->Iterations(kCountedSteps);
BENCHMARK(BM_PlantStep_Gravel)->Iterations(kCountedSteps);
BENCHMARK(BM_PlantStep_SplitMu_Locked)->Iterations(kCountedSteps);

}  // namespace
