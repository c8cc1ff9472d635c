#pragma once
// Trace columns of EcuDiagnostics (DESIGN.md §6 trace.csv est_* / ref_*): fixed names and a
// run-time, allocation-free flattening, for a simulator's logger.

#include <array>
#include <span>
#include <string_view>

#include "difflock/control/ecu_io.hpp"

namespace difflock::control {

/// Column names, in the order write_diagnostics() fills them.
inline constexpr std::array<std::string_view, 14> kDiagnosticNames{"est_omega_avg",
                                                                   "est_omega_ia",
                                                                   "est_omega_iw_front",
                                                                   "est_omega_iw_rear",
                                                                   "est_F_avg",
                                                                   "est_F_ia",
                                                                   "est_F_iw_front",
                                                                   "est_F_iw_rear",
                                                                   "est_v",
                                                                   "ref_omega_avg",
                                                                   "ref_omega_ia",
                                                                   "ref_omega_iw_front",
                                                                   "ref_omega_iw_rear",
                                                                   "est_controller_status"};

/// Writes min(out.size(), kDiagnosticNames.size()) values; the status as its enum number.
inline void write_diagnostics(const EcuDiagnostics& d, std::span<double> out) noexcept {
  std::array<double, kDiagnosticNames.size()> v{};
  for (std::size_t i = 0; i < 4; ++i) {
    v[i] = d.est_omega_radps[i];
    v[4 + i] = d.est_force_N[i];
    v[9 + i] = d.ref_omega_radps[i];
  }
  v[8] = d.est_speed_mps;
  v[13] = static_cast<double>(d.controller_status);
  for (std::size_t i = 0; i < out.size() && i < v.size(); ++i)
    out[i] = v[i];
}

}  // namespace difflock::control
