// The C API of difflock/ecu.h over control::Ecu. Design-time work (parsing and validating
// the calibration) happens in difflock_ecu_create, whose exceptions end here as status
// codes and a message; the step converts the plain structs and calls Ecu::tick (noexcept,
// no allocation).
#include "difflock/ecu.h"

#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <string_view>

#include "difflock/common/error.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/control/ecu.hpp"

namespace dc = difflock::control;

struct difflock_ecu {
  explicit difflock_ecu(const dc::Calibration& c) : ecu(c) {}
  dc::Ecu ecu;
};

namespace {

// The C enums are the C++ ones by value.
static_assert(DIFFLOCK_ECU_WHEELS == dc::kDrivenWheels);
static_assert(DIFFLOCK_ECU_DIFFERENTIALS == dc::kDifferentials);
static_assert(DIFFLOCK_PHASE_ABORTED == static_cast<int>(dc::Phase::aborted));
static_assert(DIFFLOCK_PHASE_SYNC_IW == static_cast<int>(dc::Phase::sync_iw));
static_assert(DIFFLOCK_ABORT_CONTROLLER_FAULT ==
              static_cast<int>(dc::AbortReason::controller_fault));
static_assert(DIFFLOCK_ABORT_ACTUATOR_FAULT == static_cast<int>(dc::AbortReason::actuator_fault));
static_assert(DIFFLOCK_ABORT_NOT_SYNCHRONIZED ==
              static_cast<int>(dc::AbortReason::not_synchronized));
static_assert(DIFFLOCK_CONTROLLER_BAD_INPUT == static_cast<int>(dc::ControllerStatus::bad_input));
static_assert(DIFFLOCK_CONTROLLER_QP_FAILED == static_cast<int>(dc::ControllerStatus::qp_failed));

void put_error(char* error, std::size_t size, std::string_view text) noexcept {
  if (error == nullptr || size == 0) return;
  const std::size_t n = text.size() < size - 1 ? text.size() : size - 1;
  std::memcpy(error, text.data(), n);
  error[n] = '\0';
}

}  // namespace

extern "C" {

difflock_status difflock_ecu_create(const char* calibration, size_t size, difflock_ecu** ecu,
                                    char* error, size_t error_size) {
  if (ecu != nullptr) *ecu = nullptr;
  if (ecu == nullptr || (calibration == nullptr && size > 0)) {
    put_error(error, error_size, "difflock_ecu_create: NULL argument");
    return DIFFLOCK_BAD_ARGUMENT;
  }
  try {
    const dc::Calibration c =
        dc::calibration_from_json(std::string_view(calibration, size), "calibration");
    *ecu = new difflock_ecu(c);
    put_error(error, error_size, "");
    return DIFFLOCK_OK;
  } catch (const difflock::InputError& e) {
    put_error(error, error_size, e.what());
    return DIFFLOCK_BAD_CALIBRATION;
  } catch (const std::bad_alloc&) {
    put_error(error, error_size, "difflock_ecu_create: out of memory");
    return DIFFLOCK_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    put_error(error, error_size, e.what());
    return DIFFLOCK_INTERNAL_ERROR;
  } catch (...) {
    put_error(error, error_size, "difflock_ecu_create: unknown error");
    return DIFFLOCK_INTERNAL_ERROR;
  }
}

difflock_status difflock_ecu_step(difflock_ecu* ecu, const difflock_ecu_input* in,
                                  difflock_ecu_output* out) {
  if (ecu == nullptr || in == nullptr || out == nullptr) return DIFFLOCK_BAD_ARGUMENT;
  dc::EcuInput i;
  i.t_s = in->t_s;
  for (int k = 0; k < dc::kDrivenWheels; ++k)
    i.wheel_speed_radps[static_cast<std::size_t>(k)] = in->wheel_speed_radps[k];
  i.speed_mps = in->speed_mps;
  for (int k = 0; k < dc::kDifferentials; ++k)
    i.lock_engaged[static_cast<std::size_t>(k)] = in->lock_engaged[k];
  i.grade_rad = in->grade_rad;
  i.driver_engine_request_Nm = in->driver_engine_request_Nm;
  i.engine_max_torque_Nm = in->engine_max_torque_Nm;
  i.engine_torque_Nm = in->engine_torque_Nm;
  i.engine_speed_rpm = in->engine_speed_rpm;
  dc::EcuOutput o;
  ecu->ecu.tick(i, o);
  out->engine_override = o.engine_override;
  out->engine_request_Nm = o.engine_request_Nm;
  for (int k = 0; k < dc::kDrivenWheels; ++k)
    out->brake_request_Nm[k] = o.brake_request_Nm[static_cast<std::size_t>(k)];
  for (int k = 0; k < dc::kDifferentials; ++k)
    out->lock_request[k] = o.lock_request[static_cast<std::size_t>(k)];
  out->phase = static_cast<int>(o.phase);
  out->abort_reason = static_cast<int>(o.abort_reason);
  return DIFFLOCK_OK;
}

difflock_status difflock_ecu_diagnostics_get(const difflock_ecu* ecu, difflock_ecu_diagnostics* d) {
  if (ecu == nullptr || d == nullptr) return DIFFLOCK_BAD_ARGUMENT;
  const dc::EcuDiagnostics& s = ecu->ecu.diagnostics();
  for (std::size_t k = 0; k < 4; ++k) {
    d->est_omega_radps[k] = s.est_omega_radps[k];
    d->est_force_N[k] = s.est_force_N[k];
    d->ref_omega_radps[k] = s.ref_omega_radps[k];
  }
  d->est_speed_mps = s.est_speed_mps;
  d->est_accel_mps2 = s.est_accel_mps2;
  d->ref_avg_rate_radps2 = s.ref_avg_rate_radps2;
  for (std::size_t k = 0; k < 5; ++k) {
    d->u_min[k] = s.u_min[k];
    d->u_max[k] = s.u_max[k];
    d->u_request[k] = s.u_request[k];
  }
  d->controller_status = static_cast<int>(s.controller_status);
  d->qp_iterations = s.qp_iterations;
  d->estimate_held = s.estimate_held;
  d->ia_locked_model = s.ia_locked_model;
  d->t_active_s = s.t_active_s;
  d->act_engine_residual_Nm = s.act_engine_residual_Nm;
  d->act_brake_residual_Nm = s.act_brake_residual_Nm;
  return DIFFLOCK_OK;
}

difflock_status difflock_ecu_reset(difflock_ecu* ecu) {
  if (ecu == nullptr) return DIFFLOCK_BAD_ARGUMENT;
  ecu->ecu.reset();
  return DIFFLOCK_OK;
}

difflock_status difflock_ecu_period(const difflock_ecu* ecu, double* Ts_s) {
  if (ecu == nullptr || Ts_s == nullptr) return DIFFLOCK_BAD_ARGUMENT;
  *Ts_s = ecu->ecu.calibration().Ts_s;
  return DIFFLOCK_OK;
}

difflock_status difflock_ecu_destroy(difflock_ecu* ecu) {
  delete ecu;
  return DIFFLOCK_OK;
}

const char* difflock_status_name(difflock_status status) {
  switch (status) {
    case DIFFLOCK_OK:
      return "ok";
    case DIFFLOCK_BAD_ARGUMENT:
      return "bad_argument";
    case DIFFLOCK_BAD_CALIBRATION:
      return "bad_calibration";
    case DIFFLOCK_OUT_OF_MEMORY:
      return "out_of_memory";
    case DIFFLOCK_INTERNAL_ERROR:
      return "internal_error";
  }
  return "unknown";
}

}  // extern "C"
