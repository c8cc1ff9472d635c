#include "difflock/sim/simulation.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "difflock/plant/actuators.hpp"
#include "difflock/plant/dog_clutch.hpp"
#include "difflock/plant/driver.hpp"
#include "difflock/plant/road.hpp"
#include "difflock/plant/sensors.hpp"
#include "difflock/plant/truck_params.hpp"
#include "difflock/sim/faults.hpp"
#include "difflock/sim/truck_world.hpp"

#if defined(DIFFLOCK_SIM_WITH_CONTROL)
#include "difflock/control/tuning.hpp"
#include "difflock/estimation/estimator_tuning.hpp"
#include "difflock/sim/core_ecu.hpp"
#endif

namespace difflock::sim {
namespace {

class NoControllerFactory final : public ControllerFactory {
 public:
  std::unique_ptr<EcuController> create() const override {
    return std::make_unique<NoController>();
  }
};

#if defined(DIFFLOCK_SIM_WITH_CONTROL)
/// The controller core designed for the simulated truck in its engaged gear. The ECU knows
/// its dog clutches: unless [supervisor] sets its own window, it uses [clutch]'s.
std::shared_ptr<const ControllerFactory> controller_factory(const ConfigTable& root,
                                                            const ConfigTable& sim_table,
                                                            const SimConfig& sim,
                                                            const TruckWorldSetup& world,
                                                            int gear) {
  const control::ControllerKind kind =
      control::parse_controller_kind(sim.controller, sim_table.where("controller"));
  control::EcuDesign design;
  design.config = control::from_config(root, kind);
  design.estimator = estimation::from_config(root.table("estimator"));
  // Checked for every controller, "none" too: a config is valid or not whatever runs it.
  // The brake statistic's ring buffer holds ActuatorMonitor::kMaxWindow ECU ticks.
  using Monitor = control::ActuatorMonitor;
  const int window_ticks =
      Monitor::brake_window_ticks(design.config.monitor.brake_window_s, sim.ecu_period_s);
  if (window_ticks < Monitor::kMinWindow || window_ticks > Monitor::kMaxWindow) {
    char range[96];
    std::snprintf(range, sizeof range, "must span %d..%d ECU ticks (%g..%g s at Ts = %g s)",
                  Monitor::kMinWindow, Monitor::kMaxWindow, Monitor::kMinWindow * sim.ecu_period_s,
                  Monitor::kMaxWindow * sim.ecu_period_s, sim.ecu_period_s);
    root.table("monitor").fail("brake_window_s", range);
  }
  if (sim.controller == "none") return std::make_shared<NoControllerFactory>();
  const ConfigTable sup = root.table("supervisor");
  if (!sup.has("omega_lb_radps")) {
    design.config.supervisor.omega_lb_radps = world.plant.clutch.omega_lb_radps;
  }
  if (!sup.has("omega_ub_radps")) {
    design.config.supervisor.omega_ub_radps = world.plant.clutch.omega_ub_radps;
  }
  if (!sup.has("lock_engage_time_s")) {
    design.config.supervisor.lock_engage_time_s = world.plant.clutch.t_engage_s;
  }
  const plant::TruckParams& t = world.truck;
  const double i_g = t.gear_ratio(gear);
  design.vehicle.mass_kg = t.mass_kg;
  design.vehicle.wheel_radius_m = t.wheel_radius_m;
  design.vehicle.J_e_kgm2 = t.engine_inertia_kgm2 * i_g * i_g;
  design.vehicle.J_w_kgm2 = t.wheel_inertia_kgm2;
  design.vehicle.N_ia = t.ia_ratio;
  design.vehicle.N_iw = t.iw_ratio;
  design.vehicle.gravity_mps2 = t.gravity_mps2;
  design.vehicle.brake_capacity_Nm = t.brake_capacity_Nm;
  design.Ts_s = sim.ecu_period_s;
  // The ECU knows its actuators' nominal response (for the actuator monitor).
  control::ActuatorMonitorConfig& mon = design.config.monitor;
  mon.engine_dead_time_s = t.engine_dead_time_s;
  mon.engine_lag_s = t.engine_lag_s;
  mon.brake_dead_time_s = t.brake_dead_time_s;
  mon.brake_lag_s = t.brake_lag_s;
  // ... and, for the actuator-aware controllers, their whole response with the rate limit.
  control::ActuatorModel& act = design.config.actuators;
  act.engine_dead_time_s = t.engine_dead_time_s;
  act.engine_lag_s = t.engine_lag_s;
  act.engine_rate_limit_Nm_per_s = 0.0;  // the plant's engine has none (plant.cpp)
  act.brake_dead_time_s = t.brake_dead_time_s;
  act.brake_lag_s = t.brake_lag_s;
  act.brake_rate_limit_Nm_per_s = t.brake_rate_limit_Nm_per_s;
  // ... and its engine's idle governor and AMT release (issue 13), in the engaged gear.
  mon.gear_ratio = i_g;
  mon.gearbox_efficiency = t.gearbox_efficiency;
  mon.idle_rpm = t.engine_idle_rpm;
  mon.governor_kp_Nm_per_radps = t.idle_governor_kp_Nm_per_radps;
  mon.governor_ki_Nm_per_rad = t.idle_governor_ki_Nm_per_rad;
  mon.clutch_release_rpm = t.clutch_release_rpm;
  std::shared_ptr<CoreEcuFactory> f;
  try {
    // Calibrates once: design errors (Riccati, tunings) surface here, before any run.
    f = std::make_shared<CoreEcuFactory>(std::move(design));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    sim_table.fail("controller",
                   "cannot design the '" + sim.controller + "' controller: " + e.what());
  }
  return f;
}
#else
std::shared_ptr<const ControllerFactory> controller_factory(const ConfigTable&,
                                                            const ConfigTable& sim_table,
                                                            const SimConfig& sim,
                                                            const TruckWorldSetup&, int) {
  if (sim.controller == "none") return std::make_shared<NoControllerFactory>();
  sim_table.fail("controller", "controller '" + sim.controller +
                                   "' is not available in this build yet (the controller core "
                                   "is not wired into the simulator); use 'none'");
}
#endif

/// Longest dead time, in ECU ticks, the controller's actuator monitor models (0: no
/// controller in this build).
int control_max_delay_ticks() {
#if defined(DIFFLOCK_SIM_WITH_CONTROL)
  return control::ActuatorMonitor::kMaxDelay;
#else
  return 0;
#endif
}

/// Errors raised after the tables were read (building the road, the plant) know their key
/// but not where it was written: find it in the document. Errors without a key come from
/// the combination the scenario asks for (the engine cannot hold the entry speed in this
/// gear, ...) and are placed at `fallback_key` of [scenario].
[[noreturn]] void relocate(const InputError& e, const ConfigTable& root, const char* fallback_key,
                           const std::string& context = {}) {
  const InputLocation& at = e.where();
  if (!at.file.empty()) throw e;
  std::string key = at.key.empty() ? std::string("scenario.") + fallback_key : at.key;
  const auto dot = key.find('.');
  if (dot == std::string::npos) throw e;
  root.table(key.substr(0, dot))
      .fail(key.substr(dot + 1), e.problem() + (at.key.empty() ? context : std::string()));
}

/// The plant delays its actuators by whole plant steps (at most
/// DelayLagActuator::kMaxDelaySteps) and the ECU's actuator monitor by whole ECU ticks (at
/// most ActuatorMonitor::kMaxDelay): a dead time must fit both, and be a multiple of h_s
/// (anything else would be rounded without a word).
void check_dead_times(const ConfigTable& truck, const plant::TruckParams& t, const SimConfig& sim) {
  using plant::DelayLagActuator;
  const int max_ticks = control_max_delay_ticks();
  for (const auto& [key, value] : {std::pair{"engine_dead_time_s", t.engine_dead_time_s},
                                   std::pair{"brake_dead_time_s", t.brake_dead_time_s}}) {
    const double steps = value / sim.h_s;
    char what[200];
    if (steps > DelayLagActuator::kMaxDelaySteps + 0.5) {
      std::snprintf(what, sizeof what,
                    "%g s is %.0f plant steps of sim.h_s = %g s; the actuator delay holds at "
                    "most %d steps",
                    value, steps, sim.h_s, DelayLagActuator::kMaxDelaySteps);
      truck.fail(key, what);
    }
    if (std::abs(steps - std::round(steps)) > 1e-6 * std::max(1.0, steps)) {
      std::snprintf(what, sizeof what,
                    "%g s must be a whole number of plant steps of sim.h_s = %g s (the "
                    "actuator delays whole steps)",
                    value, sim.h_s);
      truck.fail(key, what);
    }
    if (max_ticks > 0 && value / sim.ecu_period_s > max_ticks + 0.5) {
      std::snprintf(what, sizeof what,
                    "%g s is longer than the actuator monitor's %d ECU ticks of "
                    "sim.ecu_period_s = %g s",
                    value, max_ticks, sim.ecu_period_s);
      truck.fail(key, what);
    }
  }
}

/// A fault injected after the run's end would silently never happen.
void check_fault_times(const ConfigTable& t, const FaultConfig& f, const SimConfig& sim) {
  const std::pair<const char*, double> set[] = {
      {"wheel_speed_t_s", f.wheel_speed != WheelSpeedFault::none ? f.wheel_speed_t_s : 0.0},
      {"speed_bias_t_s", f.speed_bias_mps != 0.0 ? f.speed_bias_t_s : 0.0},
      {"brake_t_s", f.brake != BrakeFault::none ? f.brake_t_s : 0.0},
      {"engine_t_s", f.engine != EngineFault::none ? f.engine_t_s : 0.0},
  };
  for (const auto& [key, t_s] : set) {
    if (t_s >= sim.duration_s) {
      char what[160];
      std::snprintf(what, sizeof what,
                    "the fault starts at %g s, at or after the end of the run (sim.duration_s = "
                    "%g s): it would never happen",
                    t_s, sim.duration_s);
      t.fail(key, what);
    }
  }
}

}  // namespace

ScenarioParams scenario_from_config(const ConfigTable& t) {
  ScenarioParams p;
  p.name = t.string("name", p.name);
  p.layout = t.string("layout", p.layout, {"6x4"});
  p.gear = static_cast<int>(t.integer("gear", p.gear, 1, 32));
  p.entry_speed_kmh =
      t.number("entry_speed_kmh", p.entry_speed_kmh,
               NumberRule::above(0.0, 130.0, "trucks are limited to 90 km/h (EU 92/6/EEC)"));
  p.x0_m = t.number(
      "x0_m", p.x0_m,
      NumberRule::closed(-plant::kMaxRoadLength_m, plant::kMaxRoadLength_m, "a road under 100 km"));
  p.rigid_shafts = t.boolean("rigid_shafts", p.rigid_shafts);
  t.finish();
  return p;
}

void to_config(const ScenarioParams& p, toml::table& o) {
  o.insert_or_assign("name", p.name);
  o.insert_or_assign("layout", p.layout);
  o.insert_or_assign("gear", static_cast<int64_t>(p.gear));
  o.insert_or_assign("entry_speed_kmh", p.entry_speed_kmh);
  o.insert_or_assign("x0_m", p.x0_m);
  o.insert_or_assign("rigid_shafts", p.rigid_shafts);
}

PreparedScenario prepare(const ConfigDocument& doc) {
  const ConfigTable root(doc);
  PreparedScenario prep;
  prep.scenario = scenario_from_config(root.table("scenario"));
  const ConfigTable sim_table = root.table("sim");
  prep.sim = sim_config_from(sim_table);

  TruckWorldSetup setup;
  setup.truck = plant::truck_from_config(root.table("truck"));
  const ConfigTable road_table = root.table("road");
  plant::RoadParams road = plant::road_from_config(road_table);
  const ConfigTable clutch_table = root.table("clutch");
  setup.plant.clutch = plant::clutch_from_config(clutch_table);
  setup.sensors = plant::sensors_from_config(root.table("sensors"));
  setup.driver = plant::driver_from_config(root.table("driver"));
  const FaultConfig faults = faults_from_config(root.table("faults"));
  if (prep.scenario.gear > setup.truck.gear_count()) {
    root.table("scenario")
        .fail("gear", "expected a gear in [1, " + std::to_string(setup.truck.gear_count()) +
                          "] of truck.gear_ratios, got " + std::to_string(prep.scenario.gear));
  }
  check_dead_times(root.table("truck"), setup.truck, prep.sim);
  check_fault_times(root.table("faults"), faults, prep.sim);
  prep.controller = controller_factory(root, sim_table, prep.sim, setup, prep.scenario.gear);
  root.finish();

  // A relative map file is relative to the file that named it; the resolved config must
  // work from anywhere, so it gets the absolute path.
  std::filesystem::path base_dir;
  if (!road.map_file.empty()) {
    const InputLocation at = road_table.where("map_file");
    base_dir = std::filesystem::path(at.file).parent_path();
    road.map_file = std::filesystem::absolute(base_dir / road.map_file).lexically_normal().string();
  }
  try {
    setup.road = std::make_shared<const plant::Road>(road, base_dir);
  } catch (const InputError& e) {
    relocate(e, root, "name");
  }
  // The resolved config records the map's content, so that a rerun checks it is the same.
  road.map_fnv1a = setup.road->map_fnv1a();
  setup.plant.layout = prep.scenario.layout;
  setup.plant.gear = prep.scenario.gear;
  setup.plant.x0_m = prep.scenario.x0_m;
  setup.plant.rigid_shafts = prep.scenario.rigid_shafts;
  setup.entry_speed_mps = prep.scenario.entry_speed_kmh / 3.6;
  setup.road_end_m = road.type == "gravel" ? road.start_m + road.gravel_length_m
                                           : std::numeric_limits<double>::infinity();
  auto factory = std::make_shared<TruckWorldFactory>(std::move(setup));
  // Fail here, with the configuration's words, rather than in a run: gear out of range,
  // an engine that cannot hold the entry speed, ...
  try {
    (void)factory->create(prep.sim.h_s, prep.sim.lock_at_start);
  } catch (const InputError& e) {
    // The combination is at fault, not the entry speed alone: say which values combine.
    char context[200];
    std::snprintf(context, sizeof context,
                  " (with scenario.gear = %d, road.grade_percent = %g, road.approach_surface = "
                  "%s, truck.mass_kg = %g)",
                  prep.scenario.gear, road.grade_percent, road.approach_surface.c_str(),
                  factory->setup().truck.mass_kg);
    relocate(e, root, "entry_speed_kmh", context);
  }
  prep.plant = std::make_shared<FaultyPlantFactory>(factory, faults,
                                                    factory->setup().truck.brake_capacity_Nm);

  const auto put = [&](const char* name, auto&& writer) {
    toml::table sub;
    writer(sub);
    prep.resolved.insert_or_assign(name, std::move(sub));
  };
  put("scenario", [&](toml::table& o) { to_config(prep.scenario, o); });
  put("sim", [&](toml::table& o) { to_config(prep.sim, o); });
  const TruckWorldSetup& s = factory->setup();
  put("truck", [&](toml::table& o) { plant::to_config(s.truck, o); });
  put("road", [&](toml::table& o) { plant::to_config(road, o); });
  put("clutch", [&](toml::table& o) { plant::to_config(s.plant.clutch, o); });
  put("sensors", [&](toml::table& o) { plant::to_config(s.sensors, o); });
  put("driver", [&](toml::table& o) { plant::to_config(s.driver, o); });
  put("faults", [&](toml::table& o) { to_config(faults, o); });
  prep.controller->to_config(prep.resolved);
  return prep;
}

PreparedScenario with_controller(const PreparedScenario& base,
                                 std::shared_ptr<const ControllerFactory> controller,
                                 const std::string& controller_name) {
  PreparedScenario p = base;
  p.controller = std::move(controller);
  p.sim.controller = controller_name;
  toml::table sim_table;
  to_config(p.sim, sim_table);
  p.resolved.insert_or_assign("sim", std::move(sim_table));
  p.controller->to_config(p.resolved);
  return p;
}

RunResult run(const PreparedScenario& prep, const RunOptions& options) {
  const auto world = prep.plant->create(prep.sim.h_s, prep.sim.lock_at_start);
  const auto ecu = prep.controller->create();
  return run_closed_loop(prep.sim, *world, *ecu, options);
}

}  // namespace difflock::sim
