#include "difflock/python/python_controller.hpp"

#include <pybind11/numpy.h>
#include <cmath>
#include <string>

#include "difflock/sim/metrics.hpp"

namespace py = pybind11;

namespace difflock::python {

namespace {

constexpr const char* kOutputFields[] = {
    "engine_override", "engine_request_Nm", "brake_request_Nm", "lock_request",
    "phase",           "abort_reason"};

std::string field_list() {
  std::string s;
  for (const char* f : kOutputFields)
    s += (s.empty() ? "" : ", ") + std::string(f);
  return s;
}

std::string type_name(py::handle v) {
  return py::str(py::type::handle_of(v).attr("__name__")).cast<std::string>();
}

double torque(py::handle v, const std::string& field) {
  const double x = v.cast<double>();
  // The actuators take requests >= 0 (ecu_io.hpp); a built-in controller never sends
  // anything else, so a prototype that does is told rather than silently clipped.
  if (!std::isfinite(x) || x < 0.0) {
    throw py::value_error("EcuOutput field '" + field +
                          "': expected a finite torque >= 0 N m, got " +
                          py::repr(v).cast<std::string>());
  }
  return x;
}

template <std::size_t N>
py::sequence sized_sequence(py::handle v, const std::string& field, const char* what) {
  if (!PySequence_Check(v.ptr()) || py::isinstance<py::str>(v) ||
      py::len(v) != static_cast<std::size_t>(N)) {
    throw py::type_error("EcuOutput field '" + field + "': expected " + std::to_string(N) + " " +
                         what + ", got " + py::repr(v).cast<std::string>());
  }
  return py::reinterpret_borrow<py::sequence>(v);
}

void set_field(const std::string& name, py::handle v, control::EcuOutput& out) {
  try {
    if (name == "engine_override") {
      out.engine_override = v.cast<bool>();
    } else if (name == "engine_request_Nm") {
      out.engine_request_Nm = torque(v, name);
    } else if (name == "brake_request_Nm") {
      const py::sequence s = sized_sequence<control::kDrivenWheels>(v, name, "torques (N m)");
      for (std::size_t i = 0; i < out.brake_request_Nm.size(); ++i)
        out.brake_request_Nm[i] = torque(s[i], name);
    } else if (name == "lock_request") {
      const py::sequence s = sized_sequence<control::kDifferentials>(v, name, "booleans");
      for (std::size_t i = 0; i < out.lock_request.size(); ++i)
        out.lock_request[i] = s[i].cast<bool>();
    } else if (name == "phase") {
      out.phase = phase_from_python(v);
    } else if (name == "abort_reason") {
      out.abort_reason = abort_reason_from_python(v);
    } else {
      throw py::value_error("EcuOutput has no field '" + name + "' (fields: " + field_list() + ")");
    }
  } catch (const py::cast_error&) {
    throw py::type_error("EcuOutput field '" + name + "': cannot use a " + type_name(v) + " (" +
                         py::repr(v).cast<std::string>() + ")");
  }
}

template <typename Enum>
Enum enum_from_python(py::handle v, Enum last, const char* (*name_of)(Enum) noexcept,
                      const char* what) {
  std::string names;
  for (int i = 0; i <= static_cast<int>(last); ++i) {
    const auto e = static_cast<Enum>(i);
    if (py::isinstance<py::str>(v) && v.cast<std::string>() == name_of(e)) return e;
    names += (names.empty() ? "" : ", ") + std::string(name_of(e));
  }
  throw py::value_error(std::string("EcuOutput field '") + what + "': expected one of " + names +
                        ", got " + py::repr(v).cast<std::string>());
}

template <typename Enum>
py::list enum_names(Enum last, const char* (*name_of)(Enum) noexcept) {
  py::list l;
  for (int i = 0; i <= static_cast<int>(last); ++i)
    l.append(name_of(static_cast<Enum>(i)));
  return l;
}

}  // namespace

py::list phase_names() {
  return enum_names(control::Phase::aborted, &sim::phase_name);
}
py::list abort_reason_names() {
  return enum_names(control::AbortReason::controller_fault, &sim::abort_reason_name);
}
control::Phase phase_from_python(py::handle v) {
  return enum_from_python(v, control::Phase::aborted, &sim::phase_name, "phase");
}
control::AbortReason abort_reason_from_python(py::handle v) {
  return enum_from_python(v, control::AbortReason::controller_fault, &sim::abort_reason_name,
                          "abort_reason");
}

void ecu_output_from_python(py::handle value, control::EcuOutput& out) {
  if (value.is_none()) return;
  if (py::isinstance<control::EcuOutput>(value)) {
    out = value.cast<control::EcuOutput>();
    return;
  }
  if (py::isinstance<py::dict>(value)) {
    for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(value)) {
      if (!py::isinstance<py::str>(k)) {
        throw py::type_error("EcuOutput keys are field names (str), got " +
                             py::repr(k).cast<std::string>());
      }
      set_field(k.cast<std::string>(), v, out);
    }
    return;
  }
  bool any = false;
  for (const char* f : kOutputFields) {
    if (py::hasattr(value, f)) {
      set_field(f, value.attr(f), out);
      any = true;
    }
  }
  if (!any) {
    throw py::type_error("step() returned a " + type_name(value) +
                         ": expected a dict, a difflock.EcuOutput, an object with EcuOutput "
                         "attributes (" +
                         field_list() + ") or None");
  }
}

struct PythonControllerFactory::Shared {
  py::object step;
  py::object reset;  // None when the controller has no reset()
  std::exception_ptr error;
  ~Shared() {
    py::gil_scoped_acquire gil;
    step = py::object();
    reset = py::object();
    error = nullptr;
  }
};

namespace {

class PythonController final : public sim::EcuController {
 public:
  explicit PythonController(std::shared_ptr<PythonControllerFactory::Shared> shared)
      : shared_(std::move(shared)) {}

  void reset(const control::EcuInput& first) noexcept override {
    failed_ = shared_->error != nullptr;
    if (failed_) return;
    py::gil_scoped_acquire gil;
    try {
      if (!shared_->reset.is_none()) shared_->reset(first);
    } catch (...) {
      fail();
    }
  }

  void tick(const control::EcuInput& in, control::EcuOutput& out) noexcept override {
    out = control::EcuOutput{};
    if (!failed_) {
      py::gil_scoped_acquire gil;
      try {
        ecu_output_from_python(shared_->step(in), out);
        return;
      } catch (...) {
        fail();
      }
    }
    // Everything released, engine back to the driver: the runner ends an aborted run.
    out = control::EcuOutput{};
    out.phase = control::Phase::aborted;
    out.abort_reason = control::AbortReason::controller_fault;
  }

 private:
  void fail() noexcept {
    if (!shared_->error) shared_->error = std::current_exception();
    failed_ = true;
  }

  std::shared_ptr<PythonControllerFactory::Shared> shared_;
  bool failed_ = false;
};

}  // namespace

PythonControllerFactory::PythonControllerFactory(py::object controller)
    : shared_(std::make_shared<Shared>()) {
  if (!py::hasattr(controller, "step") || !PyCallable_Check(controller.attr("step").ptr())) {
    throw py::type_error(
        "controller: expected a built-in name (none, lqr, mpc, smc) or an object "
        "with a step(inp) method, got a " +
        type_name(controller));
  }
  shared_->step = controller.attr("step");
  shared_->reset = py::hasattr(controller, "reset") ? py::object(controller.attr("reset"))
                                                    : py::object(py::none());
}

PythonControllerFactory::~PythonControllerFactory() {
  py::gil_scoped_acquire gil;
  shared_.reset();
}

std::unique_ptr<sim::EcuController> PythonControllerFactory::create() const {
  return std::make_unique<PythonController>(shared_);
}

void PythonControllerFactory::rethrow_error() const {
  if (shared_->error) std::rethrow_exception(shared_->error);
}

}  // namespace difflock::python
