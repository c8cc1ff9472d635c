#pragma once
// Run metrics (DESIGN.md §5, thesis §4.3 (4.2)-(4.6)) and the online window accumulator.
//
// The window is [t_start, t_end]: t_start is the first ECU tick at which the supervisor's
// phase leaves `inactive` (or the first tick when locks are requested by hand), t_end the
// plant step at which the last of the three dog clutches engaged. Over it:
//   t_sync_s           = t_end - t_start                                   (4.2)
//   v_loss_mps         = v(t_start) - v(t_end)                             (4.3)
//   jerk_rms_mps3      = sqrt(1/t_sync * integral of (da/dt)^2 dt)         (4.4)
//   brake_impulse_Nms  = sum_i integral |T_bi| dt  (delivered brake torques)  (4.5)
//   engine_impulse_Nms = integral |T_e| dt  (delivered, transmission output)  (4.6)
// plus shock_energy_J (kinetic energy lost in lock impacts inside the window),
// peak_yaw_moment_Nm (max |M_z|), peak_brake_request_Nm (max over wheels and ECU ticks of
// the brake torque REQUESTED: thesis §5.6.1 compares "peak brake torque requests") and
// peak_brake_torque_Nm (max over wheels of the delivered T_bi, after the actuator).
// overspeed_max_mps (issue 16: "never speed the truck above the driver's request by more
// than a stated bound", supervisor.driver_speed_bound_mps) is max (v − v_driver) over the
// plant steps that follow an ECU tick whose phase is sync_ia or sync_iw, v the true speed,
// v_driver the driver's set speed (PlantModel::driver_speed_mps); negative when the
// synchronization only slowed the truck, NaN when no tick synchronized or the world has no
// speed-holding driver. It is not confined to the window: the ECU's phase decides.
//
// How the integrals are taken: at the plant step h, on the plant's TRUE signals.
// The torque integrals use the trapezoid rule. Jerk is the backward difference of the true
// acceleration a_k = dv/dt(t_k) of consecutive plant steps, j_k = (a_k - a_{k-1}) / h, and
// the integral of j^2 is sum_k j_k^2 h: the exact integral of the squared slope of the
// piecewise-linear interpolant of a. For an acceleration that is continuous in time (the
// plant's tire forces follow the transient slip state, continuous in time, and the friction
// maps are continuous except at a split-mu section's entry) this converges
// to (4.4) as h -> 0 with O(h) error; a jump of size da in a would instead contribute
// da^2 / h and make the number depend on h, which the tests guard against. No sensor noise
// enters: a is the plant's, not a measured or differentiated speed.
//
// A run is synchronized when all three locks engaged and the truck did not then stop,
// stall or fault before the run was due to end (runner.cpp). When the run ends before all
// three locks engaged, `synchronized` is false, t_end_s and
// t_sync_s are NaN (null in JSON), and the other window metrics are reported over
// [t_start, end of run] for diagnosis only (a failure never enters a Pareto front). When
// the controller never activated, all window metrics are NaN.

#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "difflock/control/ecu_io.hpp"
#include "difflock/sim/plant_model.hpp"

namespace difflock::sim {

/// Why a run stopped.
enum class EndReason : std::uint8_t {
  synchronized,  ///< all locked, then hold_after_lock_s elapsed (or duration with end_on_lock off)
  timeout,       ///< sim.duration_s reached before all locks engaged
  stopped,       ///< the vehicle speed fell below sim.stop_speed_mps
  road_end,      ///< the vehicle left the modelled road
  aborted,       ///< the supervisor aborted (see abort_reason)
  stalled,       ///< the plant reports a stalled engine
  plant_fault,   ///< the plant state became non-finite
};

struct Metrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  bool synchronized = false;  ///< all three differentials locked
  EndReason end = EndReason::timeout;
  control::AbortReason abort_reason = control::AbortReason::none;
  bool activated = false;  ///< the window opened
  double t_final_s = 0.0;  ///< time the run stopped

  double t_start_s = kNaN;
  double t_end_s = kNaN;
  double t_sync_s = kNaN;
  double v_loss_mps = kNaN;
  double jerk_rms_mps3 = kNaN;
  double brake_impulse_Nms = kNaN;
  double engine_impulse_Nms = kNaN;
  std::array<double, kDiffs> lock_times_s{kNaN, kNaN, kNaN};  ///< absolute engagement times
  double shock_energy_J = kNaN;
  double peak_yaw_moment_Nm = kNaN;
  double peak_brake_torque_Nm = kNaN;   ///< delivered (plant) brake torque
  double peak_brake_request_Nm = kNaN;  ///< requested by the ECU (§5.6.1)
  double overspeed_max_mps = kNaN;      ///< max (v − v_driver) while synchronizing (above)
};

/// Null (empty) for a synchronized run; otherwise "timeout", "stopped", "road_end",
/// "aborted:<reason>", "stalled", "plant:non_finite" or "never_activated" (run ended by timeout or
/// road end without the window ever opening).
std::string failure_reason(const Metrics& m);
/// Name of an abort reason ("timeout", "wheel_speed_fault", ...).
const char* abort_reason_name(control::AbortReason r) noexcept;
/// Name of a phase ("inactive", "sync_ia", "sync_iw", "done", "aborted").
const char* phase_name(control::Phase p) noexcept;

/// metrics.json contents, keys as DESIGN.md §6 plus `abort_reason` (null unless the supervisor
/// aborted the run, else abort_reason_name(), also for a run that synchronized first); NaN -> null.
nlohmann::json to_json(const Metrics& m);

/// Online accumulation of the window metrics at the plant step (no trace needed).
class MetricsWindow {
 public:
  /// Opens the window at the current truth.
  void open(const PlantTruth& now) noexcept;
  /// Adds one plant step of length h_s ending at `now` (no-op unless open).
  void add_step(const PlantTruth& now, double h_s) noexcept;
  /// Tracks the ECU's brake requests of one tick (no-op unless open).
  void add_requests(const std::array<double, 4>& brake_request_Nm) noexcept;
  /// Tracks v − v_driver of one plant step at which the ECU synchronizes (window open or
  /// not); a NaN difference (no driver speed) is ignored.
  void add_overspeed(double excess_mps) noexcept;
  /// Closes the window at `now` (t_end).
  void close(const PlantTruth& now) noexcept;
  bool is_open() const noexcept { return open_; }
  bool was_opened() const noexcept { return opened_; }
  /// Writes the window metrics into `m`; `synchronized` decides whether t_end/t_sync are
  /// reported. When the window is still open it is evaluated up to the last step added.
  void write(Metrics& m, bool synchronized) const noexcept;

 private:
  void track_peaks(const PlantTruth& now) noexcept;

  bool open_ = false;
  bool opened_ = false;
  double t0_ = 0.0, v0_ = 0.0, shock0_ = 0.0;
  double t1_ = 0.0, v1_ = 0.0, shock1_ = 0.0;
  double a_prev_ = 0.0, e_prev_ = 0.0, b_prev_ = 0.0;
  double jerk_sq_int_ = 0.0, engine_int_ = 0.0, brake_int_ = 0.0;
  double peak_yaw_ = 0.0, peak_brake_ = 0.0, peak_request_ = 0.0;
  double overspeed_ = -std::numeric_limits<double>::infinity();  ///< -inf: none tracked
};

}  // namespace difflock::sim
