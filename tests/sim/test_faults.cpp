// Fault injection ([faults], sim/faults.hpp): each fault alters exactly the signal it
// names, from its start time on, and nothing else; the table is validated like every other.
#include <gtest/gtest.h>

#include <cmath>

#include "difflock/common/config.hpp"
#include "difflock/sim/faults.hpp"
#include "difflock/sim/scenario.hpp"
#include "difflock/sim/simulation.hpp"
#include "toy_world.hpp"

namespace {

using difflock::sim::FaultConfig;
using difflock::sim::FaultyPlant;
using difflock::sim::PlantCommand;
using difflock::sim::testing::ToyParams;
using difflock::sim::testing::ToyWorld;

FaultConfig parse(const std::string& text) {
  const difflock::ConfigDocument doc = difflock::parse_config_string(text, "<test>");
  const difflock::ConfigTable root(doc);
  return difflock::sim::faults_from_config(root.table("faults"));
}

/// Runs `steps` plant steps with `cmd` and returns the last sample.
difflock::control::EcuInput advance(FaultyPlant& w, const PlantCommand& cmd, int steps) {
  for (int k = 0; k < steps; ++k)
    (void)w.step(cmd);
  difflock::control::EcuInput in;
  w.sense(in);
  return in;
}

FaultyPlant faulty(const FaultConfig& f) {
  ToyParams p;
  p.decel_mps2 = 1.0;  // wheel speeds change, so a stuck sensor is visible
  return FaultyPlant(std::make_unique<ToyWorld>(p), f, 20000.0);
}

}  // namespace

TEST(Faults, DefaultsAreNoFault) {
  EXPECT_FALSE(parse("").any());
  EXPECT_FALSE(parse("[faults]\n").any());
}

TEST(Faults, WheelSpeedNanDropoutStuckFromTheirStartTimeOnOneWheel) {
  for (const char* kind : {"nan", "dropout", "stuck"}) {
    FaultyPlant w = faulty(parse(std::string("[faults]\nwheel_speed = \"") + kind +
                                 "\"\nwheel_speed_wheel = 3\nwheel_speed_t_s = 0.5\n"));
    const PlantCommand cmd{};
    auto before = advance(w, cmd, 499);  // t = 0.499 s: healthy
    EXPECT_EQ(before.wheel_speed_radps, w.truth().omega_radps) << kind;
    auto at = advance(w, cmd, 2);  // t = 0.501 s: the fault is on
    auto later = advance(w, cmd, 300);
    for (int i : {0, 1, 3})
      EXPECT_EQ(later.wheel_speed_radps[i], w.truth().omega_radps[i]) << kind << " wheel " << i;
    const double bad = later.wheel_speed_radps[2];
    if (std::string(kind) == "nan") {
      EXPECT_TRUE(std::isnan(bad));
    }
    if (std::string(kind) == "dropout") {
      EXPECT_EQ(bad, 0.0);
    }
    if (std::string(kind) == "stuck") {
      EXPECT_EQ(bad, at.wheel_speed_radps[2]);
      EXPECT_NE(bad, w.truth().omega_radps[2]);
    }
    EXPECT_EQ(later.speed_mps, w.truth().v_mps) << kind;
  }
}

TEST(Faults, SpeedBiasAddsFromItsStartTime) {
  FaultyPlant w = faulty(parse("[faults]\nspeed_bias_mps = -1.5\nspeed_bias_t_s = 0.2\n"));
  auto in = advance(w, {}, 100);
  EXPECT_EQ(in.speed_mps, w.truth().v_mps);
  in = advance(w, {}, 200);
  EXPECT_DOUBLE_EQ(in.speed_mps, w.truth().v_mps - 1.5);
}

TEST(Faults, BrakeStuckAtZeroOrFullIgnoresTheRequestOfItsWheelOnly) {
  PlantCommand cmd;
  cmd.brake_request_Nm = {100.0, 200.0, 300.0, 400.0};
  FaultyPlant zero =
      faulty(parse("[faults]\nbrake = \"stuck_zero\"\nbrake_wheel = 2\nbrake_t_s = 0.1\n"));
  (void)advance(zero, cmd, 50);
  EXPECT_EQ(zero.truth().T_b_Nm[1], 200.0);
  (void)advance(zero, cmd, 100);
  EXPECT_EQ(zero.truth().T_b_Nm, (std::array<double, 4>{100.0, 0.0, 300.0, 400.0}));
  FaultyPlant full = faulty(parse("[faults]\nbrake = \"stuck_full\"\nbrake_wheel = 4\n"));
  (void)advance(full, PlantCommand{}, 2);
  EXPECT_EQ(full.truth().T_b_Nm, (std::array<double, 4>{0.0, 0.0, 0.0, 20000.0}));
}

TEST(Faults, EngineStuckHoldsTheRequestOfTheFaultTimeAndZeroGivesNothing) {
  PlantCommand cmd;
  cmd.engine_request_Nm = 500.0;
  FaultyPlant stuck = faulty(parse("[faults]\nengine = \"stuck\"\nengine_t_s = 0.1\n"));
  (void)advance(stuck, cmd, 150);
  cmd.engine_request_Nm = 900.0;
  (void)advance(stuck, cmd, 10);
  EXPECT_EQ(stuck.truth().T_e_Nm, 500.0);
  FaultyPlant zero = faulty(parse("[faults]\nengine = \"zero\"\n"));
  (void)advance(zero, cmd, 3);
  EXPECT_EQ(zero.truth().T_e_Nm, 0.0);
}

TEST(Faults, LockSwitchNeverReportsButTheClutchStillEngages) {
  FaultyPlant w = faulty(parse("[faults]\nlock_switch = \"iw_rear\"\n"));
  PlantCommand cmd;
  cmd.lock_request = {true, true, true};
  auto in = advance(w, cmd, 600);  // ToyWorld engages a held request after 0.5 s
  EXPECT_EQ(w.truth().locked, (std::array<bool, 3>{true, true, true}));
  EXPECT_EQ(in.lock_engaged, (std::array<bool, 3>{true, true, false}));
}

TEST(Faults, TableIsValidatedAndRoundTripsThroughTheResolvedConfig) {
  EXPECT_THROW(parse("[faults]\nwheel_speed = \"frozen\"\n"), difflock::InputError);
  EXPECT_THROW(parse("[faults]\nwheel_speed_wheel = 5\n"), difflock::InputError);
  EXPECT_THROW(parse("[faults]\nbrake_t_s = -1.0\n"), difflock::InputError);
  try {
    parse("[faults]\nbrak = \"stuck_zero\"\n");
    ADD_FAILURE() << "unknown key accepted";
  } catch (const difflock::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'brake'"), std::string::npos) << e.what();
  }
  difflock::ConfigDocument doc = difflock::sim::load_scenario("split-mu");
  difflock::sim::apply_overrides(doc, {"faults.brake=stuck_full", "faults.brake_wheel=3",
                                       "faults.lock_switch=ia", "faults.speed_bias_mps=0.5"});
  const auto prep = difflock::sim::prepare(doc);
  const difflock::ConfigDocument again =
      difflock::parse_config_string(difflock::to_toml_string(prep.resolved), "<resolved>");
  const difflock::ConfigTable root(again);
  const FaultConfig f = difflock::sim::faults_from_config(root.table("faults"));
  EXPECT_EQ(f.brake, difflock::sim::BrakeFault::stuck_full);
  EXPECT_EQ(f.brake_wheel, 3);
  EXPECT_EQ(f.lock_switch, 0);
  EXPECT_EQ(f.speed_bias_mps, 0.5);
}
