// Closed-loop real-time factor on one core (DESIGN.md section 8: >= 5 000x with the
// controller; with `none` this is plant + driver + sensors + runner [+ logging]).
//
//   taskset -c 1 build/bench/sim/bench_sim --benchmark_counters_tabular=true
//
// Instruction counts (less noisy than time on a shared machine): the "/iterations:" variants
// run a fixed number of runs; sim_s is the simulated time they cover, so
//   valgrind --tool=callgrind --toggle-collect='difflock::sim::run_closed_loop*'
//     build/bench/sim/bench_sim --benchmark_filter='controlled/split_mu_smc/iterations'
//   instructions per simulated ms = callgrind total / (1000 sim_s).
//
// RTF = simulated seconds per wall-clock second. World and controller are created once
// and reused, as a sweep thread does; the run length is fixed at 20 s (the split-mu truck
// without control has not yet stopped by then).

#include <benchmark/benchmark.h>

#include <cmath>

#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

namespace sim = difflock::sim;

namespace {

void closed_loop(benchmark::State& state, const char* scenario, bool trace, bool locked) {
  difflock::ConfigDocument doc = sim::load_scenario(scenario);
  sim::apply_overrides(doc, {"sim.duration_s=20", "sim.end_on_lock=false"});
  if (locked) sim::apply_overrides(doc, {"sim.lock_at_start=[\"ia\",\"iw_front\",\"iw_rear\"]"});
  const sim::PreparedScenario prep = sim::prepare(doc);
  auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
  auto ecu = prep.controller->create();
  double simulated_s = 0.0;
  for (auto _ : state) {
    const sim::RunResult r = sim::run_closed_loop(
        prep.sim, *world, *ecu, {.record_trace = trace, .measure_controller_time = true});
    benchmark::DoNotOptimize(r.metrics.t_final_s);
    simulated_s += r.metrics.t_final_s;
  }
  state.counters["RTF"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(closed_loop, split_mu_none_notrace, "split-mu", false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(closed_loop, split_mu_none_trace, "split-mu", true, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(closed_loop, split_mu_hand_locked, "split-mu", false, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(closed_loop, gravel_none_notrace, "gravel", false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(closed_loop, gravel_none_trace, "gravel", true, false)
    ->Unit(benchmark::kMillisecond);

namespace {
// The world alone (plant step + truth mapping), no ECU, sensors or logging: the share of
// the closed loop that belongs to the plant.
void world_steps_only(benchmark::State& state, const char* scenario) {
  const sim::PreparedScenario prep = sim::prepare(sim::load_scenario(scenario));
  auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
  sim::PlantCommand cmd;
  const long long steps = std::llround(20.0 / prep.sim.h_s);
  for (auto _ : state) {
    world->reset();
    cmd.engine_request_Nm = 3000.0;
    for (long long k = 0; k < steps; ++k)
      benchmark::DoNotOptimize(world->step(cmd));
  }
  state.counters["RTF"] = benchmark::Counter(20.0 * static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
}
}  // namespace

BENCHMARK_CAPTURE(world_steps_only, split_mu, "split-mu")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(world_steps_only, gravel, "gravel")->Unit(benchmark::kMillisecond);

namespace {
// Design-time cost of one configuration: parse the built-in text, read every table, build
// the road (gravel: two 3 000-sample profiles) and check the truck holds the entry speed.
void prepare_only(benchmark::State& state, const char* scenario) {
  for (auto _ : state) {
    const sim::PreparedScenario prep = sim::prepare(sim::load_scenario(scenario));
    benchmark::DoNotOptimize(prep.sim.h_s);
  }
}
}  // namespace

BENCHMARK_CAPTURE(prepare_only, split_mu, "split-mu")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(prepare_only, gravel, "gravel")->Unit(benchmark::kMicrosecond);

#if defined(DIFFLOCK_SIM_WITH_CONTROL)
// With the controller core (the DESIGN.md section 8 budget: >= 5 000x). Each run is one
// synchronization attempt until all locked + 2 s.
namespace {
void controlled(benchmark::State& state, const char* scenario, const char* controller) {
  difflock::ConfigDocument doc = sim::load_scenario(scenario);
  sim::apply_overrides(doc, {std::string("sim.controller=") + controller});
  const sim::PreparedScenario prep = sim::prepare(doc);
  auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
  auto ecu = prep.controller->create();
  double simulated_s = 0.0;
  for (auto _ : state) {
    const sim::RunResult r = sim::run_closed_loop(prep.sim, *world, *ecu, {.record_trace = false});
    simulated_s += r.metrics.t_final_s;
  }
  state.counters["RTF"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["sim_s"] = simulated_s;
}
}  // namespace
BENCHMARK_CAPTURE(controlled, split_mu_smc, "split-mu", "smc")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(controlled, gravel_smc, "gravel", "smc")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(controlled, split_mu_lqr, "split-mu", "lqr")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(controlled, gravel_mpc, "gravel", "mpc")->Unit(benchmark::kMillisecond);
constexpr benchmark::IterationCount kCountedRuns = 3;
BENCHMARK_CAPTURE(controlled, split_mu_smc, "split-mu", "smc")->Iterations(kCountedRuns);
BENCHMARK_CAPTURE(controlled, gravel_smc, "gravel", "smc")->Iterations(kCountedRuns);
#endif
