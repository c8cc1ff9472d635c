#pragma once
// Sliding-mode control with an exponential reaching law (issue 16, thesis ch. 6 future work:
// "The SMC could be augmented with an exponential reaching law to reduce synchronization
// time"). Controller name `smc_exp`, table [smc_exp].
//
// Same surface and residual QP as the thesis's SMC (smc.hpp, (3.68)–(3.79)); only the
// desired surface dynamics (3.75) change, per transformed state i:
//     ṡ_i = −(k_i / N(s_i)) sat(s_i/φ) − λ s_i,     N(s) = δ0 + (1 − δ0) exp(−α |s|^p).
// N(s) is the exponential reaching law of Fallaha, Saad, Kanaan and Al-Haddad, "Sliding-mode
// robot control with exponential reaching law", IEEE Trans. Ind. Electron. 58(2), 2011,
// (their (9): s˙ = −k/N(s) sign(s)): the gain is k at the surface, where the thesis's SMC
// chatters (§5.5.1), and rises to k/δ0 far from it, so the reaching phase is faster without
// a larger gain near the engagement window. sign is replaced by the thesis's boundary layer
// sat(s/φ) (3.66). λ adds the term proportional to the surface that the thesis suggests in
// §5.5.1 (Gao and Hung's exponential reaching law, "Variable structure control of
// nonlinear systems: a new approach", IEEE Trans. Ind. Electron. 40(1), 1993:
// ṡ = −ε sgn(s) − k s); λ = 0 by default, so the default law is Fallaha's alone.
// δ0 = 1 and λ = 0 give the thesis's SMC exactly (tests/control assert it).
//
// Default constants (one rule for every road, no per-case tuning): K, Q, φ, ε are the thesis
// SMC's representative tuning ([smc]'s defaults); δ0 = 0.25 makes the far-field gain 4k
// (reaching four times faster from far away, where the brakes saturate anyway); α = 1/φ
// (0.4 s/rad) puts the change from k/δ0 to k at |s| ≈ φ; p = 1; λ = 0.

#include <Eigen/Core>

#include "difflock/control/calibration.hpp"
#include "difflock/control/controller.hpp"

namespace difflock::control {

class SmcExpController final : public SyncController {
 public:
  /// Design time; throws InputError (key smc_exp.*) for a bad tuning.
  SmcExpController(const SmcExpTuning& tuning, const estimation::TransformedModel& open,
                   const estimation::TransformedModel& locked);
  /// Run time (difflock::ecu): no throw, no allocation.
  explicit SmcExpController(const SmcExpCalibration& calibration) noexcept
      : cal_(calibration), inv_phi_(1.0 / calibration.phi_radps) {}
  SmcExpCalibration calibration() const noexcept { return cal_; }
  ControllerKind kind() const noexcept override { return ControllerKind::smc_exp; }
  StepInfo step(const ControlProblem<4>& p, Vec5& u) noexcept override;
  StepInfo step(const ControlProblem<3>& p, Vec5& u) noexcept override;
  void reset() noexcept override { qp_.reset(); }

  /// The reaching-law gain k / N(s) at surface value s (rad/s), for tests.
  double reaching_gain(double k, double s) const noexcept;

 private:
  template <int N>
  StepInfo run(const ControlProblem<N>& p, const SmcMatrices<N>& c, Vec5& u) noexcept;
  SmcExpCalibration cal_;
  double inv_phi_ = 1.0;
  WarmStartedQp qp_;
};

}  // namespace difflock::control
