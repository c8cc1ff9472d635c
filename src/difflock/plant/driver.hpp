#pragma once
// Driver model (DESIGN.md section 3.7): a PI speed controller that holds the entry speed.
// Its output is a torque request at the transmission output, clipped to [0, limit] (the
// engine's full-load torque there) with conditional-integration anti-windup. During
// synchronization it is the engine's upper limit (thesis 3.1.5).

#include <toml++/toml.h>

#include "difflock/common/config.hpp"

namespace difflock::plant {

/// `[driver]` table.
struct DriverParams {
  double kp_Nm_per_mps = 2000.0;  ///< proportional gain (torque at transmission output)
  double ki_Nm_per_m = 500.0;     ///< integral gain
};
DriverParams driver_from_config(const ConfigTable& table);
void to_config(const DriverParams& p, toml::table& out);

class Driver {
 public:
  explicit Driver(const DriverParams& p = {}) noexcept : p_(p) {}
  /// Holds `v_ref` starting from the steady-state torque (integrator preloaded).
  void init(double v_ref_mps, double steady_torque_Nm) noexcept {
    v_ref_ = v_ref_mps;
    integral_ = steady_torque_Nm;
    last_ = steady_torque_Nm;
  }
  /// One driver tick of length dt with the measured speed; returns the request.
  double step(double v_meas_mps, double dt_s, double limit_Nm) noexcept;
  double request_Nm() const noexcept { return last_; }
  double v_ref_mps() const noexcept { return v_ref_; }

 private:
  DriverParams p_;
  double v_ref_ = 0.0;
  double integral_ = 0.0;
  double last_ = 0.0;
};

}  // namespace difflock::plant
