#pragma once
// The closed-loop runner: one simulated synchronization attempt (DESIGN.md §1).
//
// Each plant step h: the actuators and dog clutches receive the held commands and the world
// advances. Each ECU period Ts (h divides Ts): the sensors are sampled, the driver's PI
// request is updated, the ECU ticks, and its output becomes the held command:
//   engine request = ECU request when it overrides the engine, else the driver's request
//   brake requests = ECU brake requests
//   lock requests  = ECU lock requests OR hand requests (sim.lock_request, sim.lock_at_start)
// The run ends when (checked at ECU ticks, after the tick) the supervisor aborts, the speed
// falls below sim.stop_speed_mps or the road ends, when sim.hold_after_lock_s has passed
// after the last lock (sim.end_on_lock), or at sim.duration_s ("timeout").
//
// Re-entrant: no globals; all state lives in the arguments and the result. The loop does
// not allocate: the trace buffer is reserved from duration_s before it starts.

#include <vector>

#include "difflock/sim/ecu_controller.hpp"
#include "difflock/sim/metrics.hpp"
#include "difflock/sim/plant_model.hpp"
#include "difflock/sim/sim_config.hpp"
#include "difflock/sim/trace.hpp"

namespace difflock::sim {

struct RunOptions {
  bool record_trace = true;             ///< false: metrics only (sweeps)
  bool measure_controller_time = true;  ///< time every ECU tick with steady_clock
};

/// Wall-clock cost of the ECU ticks. Not deterministic: never compare it bit for bit.
struct ControllerTiming {
  long long ticks = 0;
  double mean_s = 0.0;
  double max_s = 0.0;
};

struct RunResult {
  Metrics metrics;
  Trace trace;  ///< empty unless RunOptions::record_trace
  ControllerTiming timing;
  long long plant_steps = 0;
};

/// Runs one closed loop on a plant and controller the caller owns (both are reset first,
/// so instances can be reused run after run on one thread). `sim` must come from
/// sim_config_from() (h divides Ts); `plant` must have been created with step sim.h_s.
RunResult run_closed_loop(const SimConfig& sim, PlantModel& plant, EcuController& controller,
                          const RunOptions& options = {});

/// Trace column names in order (for documentation and tests), given the controller's
/// diagnostic names.
std::vector<std::string> trace_column_names(const std::vector<std::string>& diagnostics);

}  // namespace difflock::sim
