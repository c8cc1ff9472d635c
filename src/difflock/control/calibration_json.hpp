#pragma once
// The JSON form of a Calibration (calibration.hpp), its validation and its identity.
// Design time (target difflock::calibration: nlohmann-json, no toml++, no LAPACK, so the C
// API and the FMU can read calibrations without the rest of the design side).
//
// Format (version 1; `difflock calibrate --out cal.json` writes it). One JSON object, keys
// in this order, every key required, no others allowed:
//   "format": "difflock-ecu-calibration", "version": 1,
//   "Ts_s": ECU period (s),
//   "controller": "none" | "lqr" | "mpc" | "smc",
//   "engine_mode": "zero" | "driver_hold" | "free" | "limit_only",
//   "limit_reference": "held" | "live",
//   "vehicle":    {mass_kg, gravity_mps2, wheel_radius_m, brake_capacity_Nm},
//   "supervisor": the keys of [supervisor] (SupervisorConfig; "reference_policy" a string),
//   "monitor":    the keys of [monitor] with the nominal actuator response
//                 (ActuatorMonitorConfig) and "model_open" / "model_locked":
//                 {b_engine, b_brake, g_avg, t_avg[4], k_avg, k_out} (MonitorModelRow),
//   "estimator":  {"T": 4x4, "open": {Phi, Gamma_u, Gamma_y0, Gamma_y1, P} (9 states),
//                  "locked": the same with 7 states} (tire_force_kf.hpp); with the option
//                 estimator.force_model = integrated_random_walk it starts with
//                 "force_model": "integrated_random_walk" and has 13 and 10 states (the key
//                 is absent for the thesis's random walk, so those files are unchanged);
//                 with estimator.brake_input = actuator_model it ends with "brake_input":
//                 "actuator_model", brake_delay_substeps, brake_alpha, brake_max_change_Nm
//                 (absent for the thesis's requests),
//   and the section of the controller only:
//   "lqr": {feedforward, integral_clamp, integral_limit_rads,
//           "open"/"locked": {K_fb, K_i, K_ff, ff_S, ff_Bs, ff_G, ff_H}},
//   "mpc": {"open"/"locked": {H, M, G_d}},
//   "smc": {phi_radps, "open"/"locked": {H, M, G, k}}.
// A matrix is an array of its rows (arrays of numbers), a vector one array. Numbers are
// written in the shortest form that reads back to the same double (nlohmann-json's
// to_chars), so a calibration survives the round trip bit for bit; NaN and infinities are
// not allowed anywhere.
//
// Validation (from_json and validate_calibration): the version, the shapes, finite values,
// the physical range of every setting (the ranges of the TOML readers in control/tuning.cpp;
// the monitor's nominal dead times and lags, which come from [truck], within [0, 1] s),
// the cross-checks of the supervisor window and the monitor's tick counts at Ts, symmetric
// positive definite QP Hessians and covariances, and a stable estimator (spectral radius
// of Phi < 1). A problem throws difflock::InputError naming the source and the dotted key
// ("cal.json: key 'supervisor.omega_lb_radps': expected a number in [0, 100], got -1").

#include <cstdint>
#include <string>
#include <string_view>

#include "difflock/control/calibration.hpp"

namespace difflock::control {

/// The canonical JSON text of `c` (deterministic: the same calibration gives the same
/// bytes), ending in a newline. Does not validate.
std::string calibration_to_json(const Calibration& c);

/// Parses and validates a calibration; `source` names it in messages (a file name).
/// Throws InputError.
Calibration calibration_from_json(std::string_view text, const std::string& source);

/// Validates `c` as from_json would (throws InputError naming `source` and the key).
void validate_calibration(const Calibration& c, const std::string& source);

/// A stable identity of the calibration: 128 bits of two FNV-1a 64 hashes of the canonical
/// JSON, formatted as a GUID "{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}" (the FMU's guid).
std::string calibration_guid(const Calibration& c);

/// FNV-1a 64 of `bytes` from `basis` (the standard offset basis by default).
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t basis = 0xcbf29ce484222325ULL);

}  // namespace difflock::control
