#pragma once
// The ECU-side interface the closed-loop runner calls (DESIGN.md §1).
//
// The plant never includes control code and the control core never includes plant code;
// the runner composes them through this interface and the plain boundary structs of
// control/ecu_io.hpp. An implementation wraps the controller core (estimator, supervisor,
// LQR/MPC/SMC, engine-torque mode) behind one tick.
//
// Contract:
//  - reset() is called once per run before the first tick, with the first sample; it puts
//    the controller back into its initial state (no memory of a previous run), so one
//    instance can be reused for many runs on one thread.
//  - tick() is called every ECU period Ts; it must be noexcept and must not allocate.
//  - diagnostics: a fixed set of named doubles (estimates `est_*`, references `ref_*`) the
//    logger records every trace row. names() is design time (called once per run);
//    diagnostics() is run time and writes exactly names().size() values.
// One instance is used by one thread at a time; distinct instances share nothing.

#include <span>
#include <string>
#include <vector>

#include "difflock/control/ecu_io.hpp"

namespace difflock::sim {

class EcuController {
 public:
  virtual ~EcuController() = default;

  /// Back to the initial state; `first` is the sample of the first tick.
  virtual void reset(const control::EcuInput& first) noexcept = 0;
  /// One ECU period: measurements in, commands out.
  virtual void tick(const control::EcuInput& in, control::EcuOutput& out) noexcept = 0;

  /// Trace column names of the diagnostics (each starts with "est_" or "ref_").
  virtual std::vector<std::string> diagnostic_names() const { return {}; }
  /// Writes the current diagnostics, out.size() == diagnostic_names().size().
  virtual void diagnostics(std::span<double> out) const noexcept { (void)out; }
};

/// `--controller none`: the driver alone. The engine stays with the driver, the brakes
/// stay released, no lock is requested and the phase stays inactive.
class NoController final : public EcuController {
 public:
  void reset(const control::EcuInput&) noexcept override {}
  void tick(const control::EcuInput&, control::EcuOutput& out) noexcept override {
    out = control::EcuOutput{};
  }
};

}  // namespace difflock::sim
