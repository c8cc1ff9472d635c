// Design time of the exponential-reaching-law SMC: the thesis SMC's matrices for the
// [smc_exp] tuning and the law's constants. The run-time step is in smc_exp.cpp.
#include "difflock/control/smc_exp.hpp"

#include "difflock/control/smc.hpp"

namespace difflock::control {

SmcExpController::SmcExpController(const SmcExpTuning& t, const estimation::TransformedModel& open,
                                   const estimation::TransformedModel& locked) {
  SmcTuning base;
  base.k = t.k;
  base.q = t.q;
  base.phi_radps = t.phi_radps;
  base.effort_eps = t.effort_eps;
  const SmcCalibration sc = SmcController(base, open, locked).calibration();
  cal_.phi_radps = t.phi_radps;
  cal_.delta0 = t.delta0;
  cal_.alpha_per_radps = t.alpha_per_radps;
  cal_.p = t.p;
  cal_.lambda_per_s = t.lambda_per_s;
  cal_.open = sc.open;
  cal_.locked = sc.locked;
  inv_phi_ = 1.0 / t.phi_radps;
}

}  // namespace difflock::control
