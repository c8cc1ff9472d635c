#pragma once
// Control allocation without online optimization (issue 16, thesis ch. 6 future work: "a
// control allocation approach in which a desired net torque per axle is first determined
// and then distributed to the available actuators using a less computationally demanding
// algorithm"). Controller name `alloc`, table [alloc].
//
// 1. Law. Every transformed speed gets a desired rate from a proportional law around its
//    reference, ω̃˙_des = −Λ (ω̃ − ω̃_ref) + [ṙ_avg, 0, ...], Λ = diag(map(bandwidth)) (1/s).
//    With the model ω̃˙ = B̃ u + G̃ F̃ that asks for the virtual control
//        v = B̃ u = ω̃˙_des − G̃ F̃,
//    i.e. a net torque per differential and on the average (v_i times the state's inertia),
//    the tire-force estimate cancelled as by the LQR's feedforward.
// 2. Allocation. u = P v with P = W⁻¹ B̃ᵀ (B̃ W⁻¹ B̃ᵀ)⁺, the W-weighted minimum-norm
//    (pseudo-inverse) solution, W = diag(w_engine, w_brake × 4). Where the free inputs cannot
//    reach v, P = W^{-1/2} (Q^{1/2} B̃ W^{-1/2})⁺ Q^{1/2} minimizes ‖Q^{1/2}(B̃ u − v)‖² first,
//    Q = diag(map(alloc.q1..q3)) with the thesis's priority (Table 4.3, [1, 10³, 1]): the
//    primary difference before the average (with equal weights the engine's average
//    demand took the brakes' authority from the difference: default-brake campaign 7/18
//    synchronized, 12/18 with the priority). Where v is reachable Q changes nothing.
// 3. Saturation redistribution (the redistributed pseudo-inverse of Virnig and Bodden,
//    "Multivariable control allocation and control law reconfiguration with nonlinear
//    actuators", AIAA 94-3609, 1994): inputs outside [u_min, u_max] are clipped and held,
//    and what they leave of v is distributed again over the remaining free inputs with
//    their own pseudo-inverse. At most 5 rounds (one input at least is fixed per round).
//    The pseudo-inverses of all 32 subsets of free inputs are computed at design time
//    (SVD, rank-deficient subsets included), so the run time is matrix-vector products
//    only: no QP, no factorization, a bounded number of operations.
// Not optimal where inputs saturate (the redistribution is greedy): the price of no
// online optimization, which is exactly what the thesis proposed to study.
//
// Default bandwidths [2, 10, 10] rad/s (avg, primary, secondary): half the bandwidth span
// ω_hi = 1 rad / (brake dead time + lag + Ts) = 20 rad/s of the study's rule (b) on the
// differences (study/bandwidth.hpp), a fifth of that on the average, whose actuator is the
// slower engine (20 ms + 120 ms).

#include <Eigen/Core>

#include "difflock/control/calibration.hpp"
#include "difflock/control/controller.hpp"

namespace difflock::control {

class AllocController final : public SyncController {
 public:
  /// Design time; throws InputError (key alloc.*) for a bad tuning.
  AllocController(const AllocTuning& tuning, const estimation::TransformedModel& open,
                  const estimation::TransformedModel& locked);
  /// Run time (difflock::ecu): no throw, no allocation.
  explicit AllocController(const AllocCalibration& calibration) noexcept : cal_(calibration) {}
  AllocCalibration calibration() const noexcept { return cal_; }
  ControllerKind kind() const noexcept override { return ControllerKind::alloc; }
  /// StepInfo::qp_iterations counts the redistribution rounds (1..5).
  StepInfo step(const ControlProblem<4>& p, Vec5& u) noexcept override;
  StepInfo step(const ControlProblem<3>& p, Vec5& u) noexcept override;
  void reset() noexcept override {}

 private:
  template <int N>
  StepInfo run(const ControlProblem<N>& p, const AllocMatrices<N>& c, Vec5& u) const noexcept;
  AllocCalibration cal_;
};

}  // namespace difflock::control
