#pragma once
// The controllers' common interface (thesis ch. 3): one fixed-size step per tick,
//     estimate (ω̃, F̃) + references + limits  ->  torque requests u = [u_e, u_b1..u_b4] (N m),
// for either configuration: N = 4 transformed states with the IA open
// ([avg, ia, iw_front, iw_rear]) or N = 3 with it locked ([avg, iw_front, iw_rear]).
//
// Design time (construction): dynamic sizes, may throw (bad tuning -> InputError, an
// unsolvable Riccati equation -> std::runtime_error). Run time (step): noexcept, no heap
// allocation, every request finite and inside [u_min, u_max]; failures are reported as
// ControllerStatus together with a safe output (brakes 0, engine at the bound nearest 0).
//
// Weight mapping (§4.4.2): with the IA open q2 weighs ω_ia (the differential being
// synchronized) and q3 both IW differences; once the IA locks q2 weighs both IW
// differences. The same mapping holds for the LQR integral weights (q4..q6 follow q1..q3),
// the MPC weights and the SMC gains and weights.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>

#include "difflock/common/invariant.hpp"
#include "difflock/control/ecu_io.hpp"
#include "difflock/control/tuning_types.hpp"
#include "difflock/estimation/model.hpp"
#include "difflock/linalg/box_qp.hpp"

namespace difflock::control {

using estimation::kInputs;
using Vec5 = Eigen::Matrix<double, kInputs, 1>;

/// Everything a controller needs at one tick, in the layout of its configuration.
template <int N>
struct ControlProblem {
  Eigen::Matrix<double, N, 1> omega = Eigen::Matrix<double, N, 1>::Zero();  ///< ω̃ estimate
  Eigen::Matrix<double, N, 1> force = Eigen::Matrix<double, N, 1>::Zero();  ///< F̃ estimate, N
  Eigen::Matrix<double, N, 1> ref = Eigen::Matrix<double, N, 1>::Zero();    ///< ω̃ references
  double ref_avg_rate = 0.0;  ///< d/dt of the average reference, rad/s² (SMC (3.72))
  Vec5 u_min = Vec5::Zero();  ///< lower limits [u_e, u_b1..u_b4]
  Vec5 u_max = Vec5::Zero();  ///< upper limits
  /// What was applied over the last period: [delivered engine torque (measured), the brake
  /// requests of the previous tick]. Only the actuator-aware controllers read it.
  Vec5 u_applied = Vec5::Zero();
};

/// Result details of one step (beyond the request itself).
struct StepInfo {
  ControllerStatus status = ControllerStatus::idle;
  int qp_iterations = 0;
};

class SyncController {
 public:
  virtual ~SyncController() = default;
  virtual ControllerKind kind() const noexcept = 0;
  /// IA open (N = 4).
  virtual StepInfo step(const ControlProblem<4>& p, Vec5& u) noexcept = 0;
  /// IA locked (N = 3).
  virtual StepInfo step(const ControlProblem<3>& p, Vec5& u) noexcept = 0;
  /// Clears the internal state (integrators, QP warm starts) before a new activation.
  virtual void reset() noexcept = 0;
};

/// Builds the controller of `config.controller` for the two models (open, IA locked) and
/// the ECU period Ts. Returns nullptr for ControllerKind::none. Validates `config`.
std::unique_ptr<SyncController> make_controller(const ControlConfig& config,
                                                const estimation::TransformedModel& open,
                                                const estimation::TransformedModel& locked,
                                                double Ts_s);

/// Per-state weights of a configuration from (avg, primary, secondary) (§4.4.2).
Eigen::VectorXd map_weights(int n_states, double w_avg, double w_primary, double w_secondary);

/// True when the problem data are finite and u_min ≤ u_max.
template <int N>
bool problem_ok(const ControlProblem<N>& p) noexcept {
  return p.omega.allFinite() && p.force.allFinite() && p.ref.allFinite() &&
         std::isfinite(p.ref_avg_rate) && p.u_min.allFinite() && p.u_max.allFinite() &&
         (p.u_min.array() <= p.u_max.array()).all();
}

/// Run-time invariant of every controller step (a no-op unless invariants are enabled,
/// common/invariant.hpp): each request finite, and inside [u_min, u_max] whenever that box
/// is usable (finite, u_min ≤ u_max); with an unusable box the safe output (0) is finite.
inline void check_request(const Vec5& u_min, const Vec5& u_max, const Vec5& u) noexcept {
#if DIFFLOCK_INVARIANTS_ENABLED
  for (int i = 0; i < kInputs; ++i) {
    DIFFLOCK_INVARIANT(std::isfinite(u(i)));
    const bool box = std::isfinite(u_min(i)) && std::isfinite(u_max(i)) && u_min(i) <= u_max(i);
    DIFFLOCK_INVARIANT(!box || (u_min(i) <= u(i) && u(i) <= u_max(i)));
  }
#else
  static_cast<void>(u_min);
  static_cast<void>(u_max);
  static_cast<void>(u);
#endif
}

/// The safe output: each request at the bound nearest zero (brakes released, engine at
/// its floor); zero where the bounds themselves are unusable.
void safe_output(const Vec5& u_min, const Vec5& u_max, Vec5& u) noexcept;

/// The output of a QP-based controller (MPC, SMC): the QP's point when it is usable
/// (optimal, or feasible at the iteration cap: qp_max_iterations), the safe output with
/// qp_failed when the QP was not convex or its input was bad.
StepInfo output_from_qp(const linalg::BoxQpResult<kInputs>& res, const Vec5& u_min,
                        const Vec5& u_max, Vec5& u) noexcept;

/// The box QP of a QP-based controller (MPC, SMC) with its warm start. A warm start is only
/// meaningful within one configuration: H and f change when the IA locks or opens, so the
/// first step after a switch starts cold.
class WarmStartedQp {
 public:
  /// Called at the start of every step with its configuration: drops the warm start if the
  /// last step was in the other one (also when the step then rejects its problem).
  void select(bool ia_locked) noexcept {
    if (ia_locked != last_locked_) qp_.reset();
    last_locked_ = ia_locked;
  }
  linalg::BoxQpSolver<kInputs>& solver() noexcept { return qp_; }
  /// Drops the warm start (a new activation).
  void reset() noexcept { qp_.reset(); }

 private:
  linalg::BoxQpSolver<kInputs> qp_;
  bool last_locked_ = false;
};

/// One step of a QP-based controller in configuration N: selects the warm start, runs the
/// controller's own `run()` (which solves with qp.solver() and writes u) and checks the
/// request invariant.
template <int N, class Run>
StepInfo qp_controller_step(WarmStartedQp& qp, const ControlProblem<N>& p, Vec5& u,
                            Run&& run) noexcept {
  qp.select(N == estimation::kLockedStates);
  const StepInfo info = run();
  check_request(p.u_min, p.u_max, u);
  return info;
}

}  // namespace difflock::control
