// libFuzzer target: the ECU tick (estimator + supervisor + controller) on arbitrary
// measurement sequences.
//
// Input bytes: [0] controller (lqr/mpc/smc), [1] engine mode, then one record per tick.
// Each field of EcuInput is drawn by a selector byte: >= 0xF0 picks a hostile value (NaN,
// ±inf, ±1e300, ±DBL_MAX, a denormal, -0, just outside the field's plausible range), else
// two more bytes give a value in the field's plausible range. Time advances by Ts with
// occasional stalls/jumps. After each tick the outputs must be:
//   - finite; brakes in [0, capacity]; the engine request, when the ECU overrides the
//     engine, in [0, the largest finite engine maximum or driver request seen so far];
//   - brakes 0 and no engine override unless synchronizing (sync_ia/sync_iw): after an
//     abort the brakes are released within that tick and the engine is back with the driver;
//   - aborted is latched; a lock request is only raised for a differential that is not
//     reported engaged while its estimated difference is inside the window (lb, ub), and
//     after an abort only engaged locks stay requested.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

#include "difflock/common/config.hpp"
#include "difflock/control/ecu.hpp"
#include "difflock/control/tuning.hpp"
#include "difflock/estimation/estimator_tuning.hpp"

namespace {

namespace dc = difflock::control;

[[noreturn]] void finding(const char* what, int tick, double value) {
  std::fprintf(stderr, "fuzz_ecu_tick finding at tick %d: %s (value %.17g)\n", tick, what, value);
  std::abort();
}

class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  bool empty() const { return i_ >= n_; }
  std::uint8_t byte() { return i_ < n_ ? d_[i_++] : 0; }
  double value(double lo, double hi) {
    const std::uint8_t sel = byte();
    if (sel >= 0xF0) {
      constexpr double inf = std::numeric_limits<double>::infinity();
      const double hostile[16] = {std::numeric_limits<double>::quiet_NaN(),
                                  inf,
                                  -inf,
                                  1e300,
                                  -1e300,
                                  std::numeric_limits<double>::max(),
                                  -std::numeric_limits<double>::max(),
                                  std::numeric_limits<double>::denorm_min(),
                                  -0.0,
                                  0.0,
                                  lo - 1.0,
                                  hi + 1.0,
                                  lo - 1e6,
                                  hi * 1e6,
                                  -hi,
                                  std::numeric_limits<double>::signaling_NaN()};
      return hostile[sel - 0xF0];
    }
    const double u = static_cast<double>(byte() << 8 | byte()) / 65535.0;
    return lo + (hi - lo) * u;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

struct Built {
  std::unique_ptr<dc::Ecu> ecu;
  dc::EcuDesign design;
};

/// One ECU per (controller, engine mode), designed once: design time is not fuzzed here.
const Built& ecu_for(int controller, int mode) {
  static Built built[3][4];
  Built& b = built[controller][mode];
  if (!b.ecu) {
    const difflock::ConfigDocument doc = difflock::parse_config_string("", "<fuzz>");
    const difflock::ConfigTable root(doc);
    const dc::ControllerKind kinds[3] = {dc::ControllerKind::lqr, dc::ControllerKind::mpc,
                                         dc::ControllerKind::smc};
    b.design.config = dc::from_config(root, kinds[controller]);
    b.design.config.engine.mode = static_cast<dc::EngineMode>(mode);
    b.design.estimator = difflock::estimation::from_config(root.table("estimator"));
    b.ecu = dc::make_ecu(b.design);
  }
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const int controller = in.byte() % 3;
  const int mode = in.byte() % 4;
  const Built& b = ecu_for(controller, mode);
  dc::Ecu& ecu = *b.ecu;
  ecu.reset();
  const double Ts = b.design.Ts_s;
  const double cap = b.design.vehicle.brake_capacity_Nm;
  const auto& sup = b.design.config.supervisor;

  dc::EcuInput x;
  dc::EcuOutput y;
  double engine_bound = 0.0;
  bool was_aborted = false;
  std::array<bool, dc::kDifferentials> prev_request{};
  for (int tick = 0; !in.empty() && tick < 4000; ++tick) {
    const std::uint8_t time_sel = in.byte();
    x.t_s += time_sel == 0xFF ? 0.0 : (time_sel == 0xFE ? 100.0 * Ts : Ts);
    for (double& w : x.wheel_speed_radps)
      w = in.value(-5.0, 60.0);
    x.speed_mps = in.value(-1.0, 25.0);
    const std::uint8_t locks = in.byte();
    for (int d = 0; d < dc::kDifferentials; ++d)
      x.lock_engaged[static_cast<std::size_t>(d)] = ((locks >> d) & 1U) != 0;
    x.grade_rad = in.value(-0.3, 0.3);
    x.driver_engine_request_Nm = in.value(0.0, 30000.0);
    x.engine_max_torque_Nm = in.value(0.0, 30000.0);
    x.engine_torque_Nm = in.value(0.0, 30000.0);
    for (double v : {x.driver_engine_request_Nm, x.engine_max_torque_Nm})
      if (std::isfinite(v)) engine_bound = std::max(engine_bound, v);

    ecu.tick(x, y);

    const bool syncing = y.phase == dc::Phase::sync_ia || y.phase == dc::Phase::sync_iw;
    for (double u : y.brake_request_Nm) {
      if (!std::isfinite(u) || u < 0.0 || u > cap)
        finding("brake request outside [0, capacity]", tick, u);
      if (!syncing && u != 0.0) finding("brake applied while not synchronizing", tick, u);
    }
    if (y.engine_override) {
      if (!syncing) finding("engine overridden while not synchronizing", tick, y.engine_request_Nm);
      const double e = y.engine_request_Nm;
      if (!std::isfinite(e) || e < 0.0 || e > engine_bound * (1.0 + 1e-12))
        finding("engine request outside [0, engine bound]", tick, e);
    }
    if (was_aborted && y.phase != dc::Phase::aborted) finding("abort not latched", tick, 0.0);
    if (y.phase == dc::Phase::aborted && y.abort_reason == dc::AbortReason::none)
      finding("aborted without a reason", tick, 0.0);
    const auto& est = ecu.diagnostics().est_omega_radps;
    for (int d = 0; d < dc::kDifferentials; ++d) {
      const auto k = static_cast<std::size_t>(d);
      if (y.lock_request[k] && !prev_request[k] && !x.lock_engaged[k]) {
        const double diff = std::abs(est[k + 1]);
        if (!(diff > sup.omega_lb_radps && diff < sup.omega_ub_radps))
          finding("lock requested outside the window", tick, diff);
      }
      if (y.phase == dc::Phase::aborted && y.lock_request[k] && !x.lock_engaged[k])
        finding("lock still requested after abort", tick, static_cast<double>(d));
    }
    prev_request = y.lock_request;
    was_aborted = y.phase == dc::Phase::aborted;
  }
  return 0;
}
