// ECU tick timing (DESIGN.md §8): estimator + supervisor + controller per tick, for each
// controller, with the supervisor active (synchronizing) so the controller runs every tick.
// Each benchmark iteration times kTicks consecutive ticks one by one (steady_clock) on a
// slowly varying spun-out input that alternates the IA configuration every 500 ticks, and
// reports the median and the 99.9th percentile per tick as counters (median_us, p999_us).
//   build/bench/control/bench_control --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "difflock/control/ecu.hpp"

using namespace difflock::control;

namespace {

constexpr int kTicks = 20000;

EcuInput input_at(int k) {
  EcuInput in;
  const double t = 0.01 * k;
  in.t_s = 1.0 + 1e-4 * (k % 1000);  // stays inside the timeout
  const double v = 11.0 + 0.3 * std::sin(0.01 * k);
  const double w0 = v / 0.5;
  const bool ia_locked = (k / 500) % 2 == 1;
  const double spin = 6.0 + 3.0 * std::sin(0.013 * k);
  in.lock_engaged = {ia_locked, false, false};
  if (ia_locked) {
    in.wheel_speed_radps = {w0 + spin, w0, w0 + spin * 0.5, w0 + spin * 0.5};
  } else {
    in.wheel_speed_radps = {w0 + spin, w0 + 0.3 * std::cos(t), w0 + 0.4, w0};
  }
  in.speed_mps = v;
  in.grade_rad = 0.0997;
  in.driver_engine_request_Nm = 3000.0;
  in.engine_max_torque_Nm = 4781.0;
  in.engine_torque_Nm = 2000.0 + 500.0 * std::sin(0.02 * k);
  return in;
}

void bench_tick(benchmark::State& state, ControllerKind kind) {
  EcuDesign d;
  d.config.controller = kind;
  d.config.supervisor.timeout_s = 1e9;
  Ecu ecu(d);
  EcuOutput out;
  std::vector<EcuInput> inputs(kTicks);
  for (int k = 0; k < kTicks; ++k)
    inputs[static_cast<std::size_t>(k)] = input_at(k);
  std::vector<double> ns(kTicks);
  std::vector<double> all;
  double qp_iterations = 0.0, qp_solves = 0.0;
  int qp_iterations_max = 0;
  for (auto _ : state) {
    ecu.reset();
    for (int k = 0; k < kTicks; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      ecu.tick(inputs[static_cast<std::size_t>(k)], out);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(out);
      ns[static_cast<std::size_t>(k)] = std::chrono::duration<double, std::nano>(t1 - t0).count();
      qp_iterations += ecu.diagnostics().qp_iterations;
      qp_iterations_max = std::max(qp_iterations_max, ecu.diagnostics().qp_iterations);
      qp_solves += 1.0;
    }
    if (out.phase != Phase::sync_ia && out.phase != Phase::sync_iw) {
      state.SkipWithError(
          "supervisor not synchronizing: the benchmark would not time the controller");
      break;
    }
    all.insert(all.end(), ns.begin(), ns.end());
  }
  if (all.empty()) return;
  std::sort(all.begin(), all.end());
  auto pct = [&](double p) {
    return all[std::min(all.size() - 1,
                        static_cast<std::size_t>(p * static_cast<double>(all.size())))];
  };
  state.counters["median_us"] = pct(0.5) * 1e-3;
  state.counters["p999_us"] = pct(0.999) * 1e-3;
  state.counters["max_us"] = all.back() * 1e-3;
  if (kind == ControllerKind::mpc_act) {
    // The horizon QP's work over the last iteration's ticks (its two configurations).
    const auto* c = static_cast<const MpcActController*>(ecu.controller());
    const auto& s4 = c->qp_open().stats();
    const auto& s3 = c->qp_locked().stats();
    const double solves = static_cast<double>(s4.solves + s3.solves);
    state.counters["qp_full_factorizations_per_solve"] =
        static_cast<double>(s4.full_factorizations + s3.full_factorizations) / solves;
    state.counters["qp_rank1_per_solve"] =
        static_cast<double>(s4.deletions + s3.deletions + s4.appends + s3.appends) / solves;
    state.counters["qp_iterations_mean"] = static_cast<double>(qp_iterations) / qp_solves;
    state.counters["qp_iterations_max"] = qp_iterations_max;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kTicks);
}

}  // namespace

BENCHMARK_CAPTURE(bench_tick, lqr, ControllerKind::lqr)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_tick, mpc, ControllerKind::mpc)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_tick, smc, ControllerKind::smc)->Unit(benchmark::kMillisecond);
// Issue 16's controllers (budget: median ≤ 5 µs, 99.9th percentile ≤ 20 µs).
BENCHMARK_CAPTURE(bench_tick, mpc_act, ControllerKind::mpc_act)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_tick, smc_exp, ControllerKind::smc_exp)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_tick, alloc, ControllerKind::alloc)->Unit(benchmark::kMillisecond);
