// `difflock calibrate`: the ECU's calibration for one scenario and controller, as JSON
// (control/calibration_json.hpp documents the format). It is exactly the calibration the
// simulator constructs its ECU from (sim::CoreEcuFactory), so `difflock simulate` with the
// same arguments runs this data.

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "difflock/cli/calibration_support.hpp"
#include "difflock/cli/commands.hpp"
#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/control/calibration_json.hpp"
#include "difflock/sim/core_ecu.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"

namespace difflock::cli {

control::Calibration calibration_for(const CalibrationOptions& o) {
  if (o.controller == "none") {
    throw InputError({"command line", 0, "--controller"},
                     "needs a controller to calibrate (lqr|mpc|smc|mpc_act|smc_exp|alloc)");
  }
  ConfigDocument doc = sim::load_scenario(o.scenario);
  apply_override(doc, "sim.controller=\"" + o.controller + "\"");
  sim::apply_overrides(doc, o.sets);
  const sim::PreparedScenario prep = sim::prepare(doc);
  const auto* core = dynamic_cast<const sim::CoreEcuFactory*>(prep.controller.get());
  if (core == nullptr) {
    throw InputError({"command line", 0, "--controller"},
                     "this build's simulator has no controller core to calibrate");
  }
  return core->calibration();
}

void add_calibration_options(CLI::App& cmd, CalibrationOptions& o) {
  cmd.add_option("--scenario", o.scenario,
                 "built-in scenario (split-mu, gravel) or a scenario TOML file")
      ->capture_default_str();
  cmd.add_option("--controller", o.controller,
                 "controller to calibrate (lqr, mpc, smc, mpc_act, smc_exp, alloc)")
      ->required()
      ->check(CLI::IsMember(sim::controller_names()));
  cmd.add_option("--set", o.sets, "override a configuration key: KEY=VALUE (repeatable)");
}

namespace {

struct CalibrateOptions {
  CalibrationOptions cal;
  std::string out;
  bool force = false;
};

int calibrate(const CalibrateOptions& o) {
  const auto target = check_output_file(o.out, o.force);  // refused before any work
  const control::Calibration cal = calibration_for(o.cal);
  write_file_atomically(check_output_file(target, o.force), control::calibration_to_json(cal));
  std::cout << "difflock calibrate: " << o.cal.scenario << ", controller " << o.cal.controller
            << ", Ts " << cal.Ts_s << " s, calibration " << control::calibration_guid(cal)
            << ", wrote " << target.string() << "\n";
  return kExitOk;
}

}  // namespace

void add_calibrate(CLI::App& app, Action& action) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand("calibrate",
                                 "Write the ECU calibration (gains, matrices, thresholds) as JSON");
  add_calibration_options(*cmd, o->cal);
  cmd->add_option("--out", o->out, "calibration file to write (JSON)")->required();
  add_force_flag(*cmd, o->force);
  cmd->callback([o, &action] { action = [o] { return calibrate(*o); }; });
}

}  // namespace difflock::cli
