#pragma once
// Open-loop scenario runs for the plant tests: the truck with its driver on one of the
// thesis roads, no synchronization controller (locks only by hand).

#include <cmath>
#include <string>

#include "difflock/plant/driver.hpp"
#include "difflock/plant/plant.hpp"

namespace difflock::plant::testing {

struct Scenario {
  std::string road = "split_mu";  ///< "split_mu" or "gravel"
  std::string layout = "6x4";
  double h_s = PlantConfig{}.h_s;  ///< the plant's default step (the laws must hold at it)
  double ecu_s = 0.01;             ///< driver rate
  LockMask locks = 0;              ///< held from t = 0 (closed by hand at the start)
};

inline int gear_of(const Scenario& s) {
  return s.road == "gravel" ? 6 : 9;
}
inline double entry_speed_mps(const Scenario& s) {
  return (s.road == "gravel" ? 15.0 : 40.0) / 3.6;
}

inline Plant make_plant(const Scenario& s, const TruckParams& truck = {}) {
  RoadParams rp;
  rp.type = s.road;
  PlantConfig cfg;
  cfg.layout = s.layout;
  cfg.gear = gear_of(s);
  cfg.h_s = s.h_s;
  Plant p(truck, Road(rp), cfg);
  p.init_steady_state(entry_speed_mps(s));
  return p;
}

/// Runs to `t_end_s` with the PI driver at the ECU rate; calls `each(p)` after every step.
template <class F>
void run(Plant& p, const Scenario& s, double t_end_s, F&& each) {
  Driver driver;
  driver.init(entry_speed_mps(s), p.steady_state_engine_torque_Nm());
  if (s.locks) p.force_locks(s.locks);
  PlantInput in;
  in.lock_request = s.locks;
  in.engine_request_Nm = p.steady_state_engine_torque_Nm();
  const long long n = std::llround(t_end_s / s.h_s);
  const long long per_tick = std::llround(s.ecu_s / s.h_s);
  for (long long k = 0; k < n; ++k) {
    if (k % per_tick == 0) {
      in.engine_request_Nm = driver.step(p.outputs().v_mps, s.ecu_s, p.outputs().engine_limit_Nm);
    }
    p.step(in);
    each(p);
  }
}

}  // namespace difflock::plant::testing
