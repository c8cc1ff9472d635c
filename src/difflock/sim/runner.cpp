#include "difflock/sim/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace difflock::sim {
namespace {

struct Column {
  std::string name;
  ColumnKind kind;
};

std::vector<Column> columns(const std::vector<std::string>& diagnostics) {
  std::vector<Column> c;
  const auto real = [&](const std::string& n) { c.push_back({n, ColumnKind::real}); };
  const auto per_wheel = [&](const std::string& p) {
    for (int i = 1; i <= kWheels; ++i)
      real(p + std::to_string(i));
  };
  real("t");
  real("x");
  real("v");
  real("a");
  per_wheel("omega_");
  per_wheel("F_");
  per_wheel("Fz_");
  real("T_e");
  per_wheel("T_b");
  for (const char* d : kDiffNames)
    c.push_back({std::string("lock_") + d, ColumnKind::flag});
  for (const char* d : kDiffNames)
    real(std::string("lock_dw_") + d);
  per_wheel("mu_");
  real("yaw_moment");
  real("shock_energy");
  real("engine_speed_rpm");
  c.push_back({"clutch_engaged", ColumnKind::flag});
  real("clutch_slip_radps");
  real("T_shaft_prop");
  per_wheel("T_halfshaft_");
  per_wheel("meas_omega_");
  real("meas_v");
  for (const char* d : kDiffNames)
    c.push_back({std::string("meas_lock_") + d, ColumnKind::flag});
  real("meas_T_e");
  real("meas_T_e_max");
  real("driver_T_e");
  for (const auto& d : diagnostics)
    real(d);
  c.push_back({"req_engine_override", ColumnKind::flag});
  real("req_T_e");
  per_wheel("req_T_b");
  for (const char* d : kDiffNames)
    c.push_back({std::string("req_lock_") + d, ColumnKind::flag});
  real("cmd_T_e");
  c.push_back({"phase", ColumnKind::phase});
  return c;
}

double flag(bool b) noexcept {
  return b ? 1.0 : 0.0;
}

class RowWriter {
 public:
  explicit RowWriter(std::span<double> row) : row_(row) {}
  void put(double x) noexcept { row_[i_++] = x; }
  template <class A>
  void put_all(const A& a) noexcept {
    for (auto x : a)
      put(static_cast<double>(x));
  }

 private:
  std::span<double> row_;
  std::size_t i_ = 0;
};

void log_row(Trace& trace, const PlantTruth& tr, const control::EcuInput& in,
             const control::EcuOutput& out, const PlantCommand& cmd,
             std::span<const double> diag) noexcept {
  const std::span<double> row = trace.append_row();
  if (row.empty()) return;
  RowWriter w(row);
  w.put(tr.t_s);
  w.put(tr.x_m);
  w.put(tr.v_mps);
  w.put(tr.a_mps2);
  w.put_all(tr.omega_radps);
  w.put_all(tr.F_N);
  w.put_all(tr.Fz_N);
  w.put(tr.T_e_Nm);
  w.put_all(tr.T_b_Nm);
  for (bool b : tr.locked)
    w.put(flag(b));
  w.put_all(tr.lock_dw_radps);
  w.put_all(tr.mu);
  w.put(tr.yaw_moment_Nm);
  w.put(tr.shock_energy_J);
  w.put(tr.engine_speed_rpm);
  w.put(flag(tr.clutch_engaged));
  w.put(tr.clutch_slip_radps);
  w.put(tr.T_shaft_prop_Nm);
  w.put_all(tr.T_halfshaft_Nm);
  w.put_all(in.wheel_speed_radps);
  w.put(in.speed_mps);
  for (bool b : in.lock_engaged)
    w.put(flag(b));
  w.put(in.engine_torque_Nm);
  w.put(in.engine_max_torque_Nm);
  w.put(in.driver_engine_request_Nm);
  w.put_all(diag);
  w.put(flag(out.engine_override));
  w.put(out.engine_request_Nm);
  w.put_all(out.brake_request_Nm);
  for (bool b : out.lock_request)
    w.put(flag(b));
  w.put(cmd.engine_request_Nm);
  w.put(static_cast<double>(static_cast<int>(out.phase)));
}

bool all(const std::array<bool, kDiffs>& a) noexcept {
  return std::all_of(a.begin(), a.end(), [](bool b) { return b; });
}
bool any(const std::array<bool, kDiffs>& a) noexcept {
  return std::any_of(a.begin(), a.end(), [](bool b) { return b; });
}

}  // namespace

std::vector<std::string> trace_column_names(const std::vector<std::string>& diagnostics) {
  std::vector<std::string> n;
  for (auto& c : columns(diagnostics))
    n.push_back(std::move(c.name));
  return n;
}

RunResult run_closed_loop(const SimConfig& sim, PlantModel& plant, EcuController& controller,
                          const RunOptions& options) {
  using clock = std::chrono::steady_clock;
  RunResult result;
  const long long n_tick = sim.steps_per_tick();
  const long long decimation = std::max<long long>(1, sim.trace_decimation);
  const long long max_steps = std::llround(std::ceil(sim.duration_s / sim.h_s - 1e-9));
  const double h = sim.h_s;
  const double Ts = sim.ecu_period_s;

  // Design time: diagnostics buffer and trace layout, sized for the longest run.
  const std::vector<std::string> diag_names = controller.diagnostic_names();
  std::vector<double> diag(diag_names.size(), 0.0);
  if (options.record_trace) {
    for (auto& c : columns(diag_names))
      result.trace.add_column(std::move(c.name), c.kind);
    result.trace.reserve_rows(static_cast<std::size_t>(max_steps / decimation + 2));
  }

  std::array<bool, kDiffs> hand{};
  for (int i = 0; i < kDiffs; ++i)
    hand[i] = sim.lock_request[i] || sim.lock_at_start[i];
  const bool hand_activation = any(hand);

  plant.reset();
  Metrics& m = result.metrics;
  MetricsWindow window;
  control::EcuInput in;
  control::EcuOutput out;
  PlantCommand cmd;
  double tick_time_sum = 0.0;
  double t_all_locked = Metrics::kNaN;
  double t_released = Metrics::kNaN;  // a spin_gone release the supervisor re-armed after
  bool ended = false;
  // The overspeed metric's reference for the plant steps after this tick: the driver's
  // set speed while the ECU synchronizes, NaN (not tracked) otherwise.
  double overspeed_ref_mps = Metrics::kNaN;

  const auto note_locks = [&](const PlantTruth& tr) noexcept {
    // Once all were locked together every lock time is known: nothing left to note.
    if (!std::isnan(t_all_locked)) return;
    for (int i = 0; i < kDiffs; ++i)
      if (tr.locked[i] && std::isnan(m.lock_times_s[i])) m.lock_times_s[i] = tr.t_s;
    if (std::isnan(t_all_locked) && all(tr.locked)) {
      t_all_locked = tr.t_s;
      window.close(tr);
    }
  };

  note_locks(plant.truth());
  long long k = 0;
  // k mod n_tick and k mod decimation, kept as counters (a 64-bit division per plant step
  // was a measurable share of the loop).
  long long tick_phase = 0, row_phase = 0;
  for (;; ++k) {
    // Only trace rows need the whole truth (PlantModel::step_truth()).
    const PlantTruth& tr = plant.step_truth();
    const bool tick_now = tick_phase == 0;
    if (++tick_phase == n_tick) tick_phase = 0;
    const bool row_now = row_phase == 0;
    if (++row_phase == decimation) row_phase = 0;
    if (tick_now) {
      plant.sense(in);
      in.driver_engine_request_Nm = plant.driver_request(Ts);
      if (k == 0) controller.reset(in);
      if (options.measure_controller_time) {
        const auto t0 = clock::now();
        controller.tick(in, out);
        const double dt = std::chrono::duration<double>(clock::now() - t0).count();
        tick_time_sum += dt;
        result.timing.max_s = std::max(result.timing.max_s, dt);
      } else {
        controller.tick(in, out);
      }
      ++result.timing.ticks;
      cmd.engine_request_Nm =
          out.engine_override ? out.engine_request_Nm : in.driver_engine_request_Nm;
      cmd.brake_request_Nm = out.brake_request_Nm;
      for (int i = 0; i < kDiffs; ++i)
        cmd.lock_request[i] = out.lock_request[i] || hand[i];

      if (!window.was_opened() && (out.phase != control::Phase::inactive || hand_activation)) {
        window.open(tr);
        if (all(tr.locked)) window.close(tr);
      }
      window.add_requests(out.brake_request_Nm);
      overspeed_ref_mps =
          out.phase == control::Phase::sync_ia || out.phase == control::Phase::sync_iw
              ? plant.driver_speed_mps()
              : Metrics::kNaN;
      // supervisor.spin_gone_time_s releases a synchronization and re-arms (phase inactive,
      // reason spin_gone): the run ends released once no new spin-out has come for
      // hold_after_lock_s, as a synchronized run ends that long after its last lock.
      const bool released = out.phase == control::Phase::inactive &&
                            out.abort_reason == control::AbortReason::spin_gone;
      if (!released) {
        t_released = Metrics::kNaN;
      } else if (std::isnan(t_released)) {
        t_released = tr.t_s;
      }
      if (out.phase == control::Phase::aborted ||
          (released && tr.t_s >= t_released + sim.hold_after_lock_s - 0.5 * h)) {
        m.end = EndReason::aborted;
        m.abort_reason = out.abort_reason;
        ended = true;
      } else if (tr.v_mps < sim.stop_speed_mps) {
        m.end = EndReason::stopped;
        ended = true;
      } else if (tr.road_end) {
        m.end = EndReason::road_end;
        ended = true;
      }
    }
    if (sim.end_on_lock && !std::isnan(t_all_locked) &&
        tr.t_s >= t_all_locked + sim.hold_after_lock_s - 0.5 * h) {
      m.end = EndReason::synchronized;
      ended = true;
    }
    if (!ended && k >= max_steps) {
      m.end = std::isnan(t_all_locked) ? EndReason::timeout : EndReason::synchronized;
      ended = true;
    }
    if (options.record_trace && (row_now || ended)) {
      controller.diagnostics(diag);
      log_row(result.trace, plant.truth(), in, out, cmd, diag);
    }
    if (ended) break;

    const PlantHealth health = plant.step(cmd);
    const PlantTruth& next = plant.step_truth();
    window.add_step(next, h);
    window.add_overspeed(next.v_mps - overspeed_ref_mps);
    note_locks(next);
    if (health != PlantHealth::ok) {
      m.end = health == PlantHealth::stalled ? EndReason::stalled : EndReason::plant_fault;
      ended = true;
      ++k;
      if (options.record_trace) {
        controller.diagnostics(diag);
        log_row(result.trace, plant.truth(), in, out, cmd, diag);
      }
      break;
    }
  }

  result.plant_steps = k;
  m.t_final_s = plant.truth().t_s;
  // All locks engaged is not enough: a truck that then stops, stalls or faults before the
  // run was due to end (hold_after_lock_s after the last lock, or duration_s with
  // end_on_lock off), e.g. one locked by hand from the start that rolls to a stop, did not
  // get through, so it is not synchronized.
  const bool failed_after_lock =
      (m.end == EndReason::stopped || m.end == EndReason::stalled ||
       m.end == EndReason::plant_fault) &&
      (!sim.end_on_lock || !(m.t_final_s >= t_all_locked + sim.hold_after_lock_s - 0.5 * h));
  // A plant that went non-finite invalidates the run, even after every lock engaged: it is
  // a numerical failure, never a synchronized result.
  m.synchronized =
      !std::isnan(t_all_locked) && !failed_after_lock && m.end != EndReason::plant_fault;
  window.write(m, m.synchronized);
  if (result.timing.ticks > 0) {
    result.timing.mean_s = tick_time_sum / static_cast<double>(result.timing.ticks);
  }
  return result;
}

}  // namespace difflock::sim
