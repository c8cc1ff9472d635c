#pragma once
// A controller written in Python, in the closed loop of the C++ simulator.
//
// difflock.simulate(..., controller=obj) wraps `obj` in PythonControllerFactory and swaps it
// in for the built-in controller (sim::with_controller): the plant, sensors, actuators and
// the runner are exactly those of a built-in run. Every ECU tick takes the GIL and calls
// obj.step(inp) with an EcuInput (control/ecu_io.hpp names; per-wheel fields as numpy
// arrays) and reads the EcuOutput fields back from what it returns: a dict, an EcuOutput,
// any object with some of the fields as attributes, or None (all defaults). Fields left out
// keep their defaults: no engine override, zero brake torques, no lock requests, phase
// inactive. obj.reset(inp), when defined, is called before the first tick of a run.
//
// This is the prototyping path, not the ECU: a Python step allocates and may raise. Run
// time stays noexcept at the EcuController boundary: the first exception raised by the
// Python code (or a return value that is not an EcuOutput) is kept, the tick answers
// "aborted, controller_fault" with everything released, which ends the run at once, and
// PythonControllerFactory::rethrow_error() raises it again after the run.

#include <pybind11/pybind11.h>
#include <exception>
#include <memory>

#include "difflock/control/ecu_io.hpp"
#include "difflock/sim/simulation.hpp"

namespace difflock::python {

/// Fills `out` from `value` (dict, EcuOutput, object with attributes, or None) over the
/// defaults. Throws pybind11::type_error / value_error naming the field for a bad value and,
/// for a dict, an unknown key. Needs the GIL.
void ecu_output_from_python(pybind11::handle value, control::EcuOutput& out);

/// Names of the Phase and AbortReason values as written in trace.csv and metrics.json.
pybind11::list phase_names();
pybind11::list abort_reason_names();
control::Phase phase_from_python(pybind11::handle value);
control::AbortReason abort_reason_from_python(pybind11::handle value);

class PythonControllerFactory final : public sim::ControllerFactory {
 public:
  /// `controller` must have a callable `step`. Needs the GIL.
  explicit PythonControllerFactory(pybind11::object controller);
  ~PythonControllerFactory() override;
  PythonControllerFactory(const PythonControllerFactory&) = delete;
  PythonControllerFactory& operator=(const PythonControllerFactory&) = delete;

  /// Takes the GIL itself (sim::run calls it with the GIL released).
  std::unique_ptr<sim::EcuController> create() const override;

  /// Raises the first error a controller of this factory caught, if any. Needs the GIL.
  void rethrow_error() const;

  struct Shared;  // the Python object and the first error, shared with the controllers

 private:
  std::shared_ptr<Shared> shared_;
};

}  // namespace difflock::python
