#pragma once
// Horizon MPC on the synchronization model with the actuator dynamics (issue 16 item 1).
// Controller name `mpc_act`, table [mpc_act]; the actuator data come from what the ECU
// knows of its actuators (ActuatorModel, set like the actuator monitor's nominal response).
//
// Model, per ECU tick Ts, for each input channel c (engine, brakes 1..4) with dead time d_c
// (whole ticks, nearest) and first-order lag τ_c (a_c = exp(−Ts/τ_c)), exact for a request
// held over the tick:
//     y_{k+1}  = a ∘ y_k + (1 − a) ∘ w_k,            w_k = u_{k−d}  (the delay chain)
//     ω̃_{k+1}  = ω̃_k + B̃ [τ(1 − a) ∘ y_k + (Ts − τ(1 − a)) ∘ w_k] + Ts G̃ F̃,
// y the delivered torques, F̃ the estimator's tire forces held over the horizon (the
// thesis's random-walk assumption, as in its one-step MPC). The delay chain holds this
// controller's own past requests; the engine's lag state is the measured delivered torque
// (ControlProblem::u_applied), the brakes' is predicted from the requests (they are not
// measured). The first tick after an activation starts from brakes 0 and the engine at its
// measured torque, held.
//
// Decision: the requests over the horizon in kMpcActBlocks move blocks
// (mpc_act.blocks, ticks, summing to mpc_act.horizon ≤ 30), 5 inputs each: 15 variables.
// Cost over the horizon
//     J = Σ_{j=1..H} ‖ω̃_{k+j} − ω̃_ref,j‖²_Q + Σ_b ‖U_b − U_{b−1}‖²_R + ε Σ_b n_b ‖U_b‖²,
// U_{−1} = the last request, n_b the block length, Q = diag(map(q1, q2, q3)) (§4.4.2),
// R = diag(r_move), ω̃_ref,j the supervisor's references with the average's moving at its
// rate ṙ. Weighting moves instead of absolute torque removes the standing error of the
// thesis's one-step MPC (DESIGN.md §2); ε only breaks the engine-against-brakes redundancy
// (B̃ has rank < 5) toward the least effort.
// Constraints: every block inside [u_min, u_max]; the first block, the one applied, also
// within rate_limit·τ_c of the lag output it will meet (predicted from the delay chain): a
// first-order lag moves at (w − y)/τ, so this keeps the plant's rate limit inactive and the
// prediction exact. Later blocks are a plan only and get the plain limits.
// The QP (15 variables, H constant) is condensed at design time (mpc_act_design.cpp) and
// solved at run time with linalg::FactoredBoxQp, whose Cholesky factor is kept across
// ticks and updated by rank-one deletions/appends on working-set changes.
//
// Default weights (one rule for every road and actuator setting): q = 1e4 on every
// difference and r_move = 1e-2 on every input put the nominal bandwidth (q b² / (r Ts²))^¼
// of one difference (b = √2/J_w, two opposed brakes) at 52 rad/s without actuator
// dynamics; the horizon's model of the dead time and lag then slows it to what the
// actuators allow. The average gets 10⁻³ of that (q1 = 10), the thesis's priority of the
// synchronized difference over the average (Table 4.3, Q_SMC = diag(1, 10³, 1)): the
// average's reference (1 + κ_ref) v̂/r is a wish the saturated engine often cannot meet on
// low µ (2-4 rad/s short in the robustness campaign), and with equal weights the MPC kept
// the brakes off the differences to spare the average, leaving the primary difference at
// 0.2-0.6 rad/s instead of 0.85 (the lower window edge) so its lock rarely held the window
// for the clutch's engagement time. Measured on the campaign (robustness.hpp), activated
// runs synchronized, default / slow / random brakes: q1 = 1e4: 13/18, 18/20, 31/59;
// q1 = 10: 18/18, 19/20, 53/59.
// Horizon 20 ticks = 0.2 s, twice the slowest brake setting of the issue (30 + 60 ms) plus
// Ts; blocks 1 + 3 + 16. ε = 1e-6: holding 5 kN m costs a standing error below 1e-3 rad/s.

#include <Eigen/Core>
#include <array>

#include "difflock/control/calibration.hpp"
#include "difflock/control/controller.hpp"
#include "difflock/linalg/factored_box_qp.hpp"

namespace difflock::control {

class MpcActController final : public SyncController {
 public:
  /// Design time: condenses the QP. Throws InputError (key mpc_act.* or the actuator data)
  /// for a bad tuning or actuator model.
  MpcActController(const MpcActTuning& tuning, const ActuatorModel& actuators,
                   const estimation::TransformedModel& open,
                   const estimation::TransformedModel& locked, double Ts_s);
  /// Run time (difflock::ecu): no throw, no allocation (the Hessians' factorizations are
  /// computed here, in fixed storage).
  explicit MpcActController(const MpcActCalibration& calibration) noexcept;
  MpcActCalibration calibration() const noexcept { return cal_; }
  ControllerKind kind() const noexcept override { return ControllerKind::mpc_act; }
  StepInfo step(const ControlProblem<4>& p, Vec5& u) noexcept override;
  StepInfo step(const ControlProblem<3>& p, Vec5& u) noexcept override;
  void reset() noexcept override;

  using Qp = linalg::FactoredBoxQp<kMpcActVars>;
  const Qp& qp_open() const noexcept { return qp4_; }
  const Qp& qp_locked() const noexcept { return qp3_; }
  /// The QP the last step solved (nullptr before the first, or when that step had bad
  /// input and solved none): its result carries the step's iterations and factorization
  /// work (FactoredBoxQpResult::work), its stats() the totals since construction.
  const Qp* last_qp() const noexcept {
    return last_solved_ == 0 ? nullptr : (last_solved_ == 3 ? &qp3_ : &qp4_);
  }
  /// Predicted delivered torques (the lag states) at the last step.
  const Vec5& actuator_state() const noexcept { return y_; }

 private:
  template <int N>
  StepInfo run(const ControlProblem<N>& p, const MpcActMatrices<N>& c, Qp& qp, Vec5& u) noexcept;
  /// The request applied d ticks ago (hist(0): last tick's).
  const Vec5& hist(int ago) const noexcept;
  void push(const Vec5& u) noexcept;
  void setup() noexcept;

  MpcActCalibration cal_;
  Eigen::Matrix<int, 5, 1> delay_ = Eigen::Matrix<int, 5, 1>::Zero();
  Qp qp4_, qp3_;
  std::array<Vec5, kMpcActMaxDelay + 1> ring_{};
  int head_ = 0;
  Vec5 y_ = Vec5::Zero();
  bool primed_ = false;
  bool last_locked_ = false;
  int last_solved_ = 0;  ///< states of the QP the last step solved (4, 3; 0: none)
};

}  // namespace difflock::control
