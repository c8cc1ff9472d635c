#pragma once
// The nonlinear truck plant (DESIGN.md section 3): longitudinal vehicle motion (2.1) with
// grade, rolling resistance and aero drag; normal loads with pitch transfer; Magic Formula
// tires on a transient (relaxation-length) slip state; a rigid driveline of constrained
// shafts for any layout and lock state, joined to the wheels by compliant half shafts and to
// the gearbox by a compliant propeller shaft; an AMT friction clutch between the crank and the
// gearbox with an idle governor; engine (full-load curve, gearbox, dead time + lag) and
// friction brakes (dead time, lag, rate limit, capacity, stick/slip); dog clutches with an
// engagement window and a momentum-conserving plastic impact of the differential-side
// inertias when a lock closes (the springs carry the shock on to the wheels). The plant
// knows nothing of the controllers: it takes torque and lock requests and reports true
// signals.
//
// Usage (the closed-loop runner owns the ECU rate, the sensors and the driver):
//
//   plant::TruckParams truck = plant::truck_from_config(root.table("truck"));
//   plant::Road road(plant::road_from_config(root.table("road")), base_dir);
//   plant::PlantConfig cfg;  cfg.h_s = 1e-3;  cfg.gear = 9;  cfg.layout = "6x4";
//   plant::Plant p(truck, road, cfg);
//   p.init_steady_state(40 / 3.6);            // on the approach, all diffs open
//   plant::PlantInput in;                     // held by the runner between ECU ticks
//   in.engine_request_Nm = ...;               // at the transmission output, >= 0
//   in.brake_request_Nm[i] = ...;             // driven wheel i, 0..capacity
//   in.lock_request = mask;                   // bit k = lock differential k
//   for (...) { p.step(in); const plant::PlantOutputs& y = p.outputs(); ... }
//
// Integration: fixed step h, staggered (leapfrog-like) between the driveline and the tires,
// second order for the smooth parts. The shaft speeds and the vehicle speed are advanced with
// the tire forces of the step's middle (computed at the end of the step before), the
// actuator torques as the mean of the actuator outputs at the step's two ends, the
// resistance at the middle speed (extrapolated with the last step's acceleration) and the
// shaft springs by the trapezoidal rule; the position by the trapezoidal rule. Then the tire
// forces for the next step are the Magic Formula of the transient slips at the middle of that
// step: the slips relax over the step from one middle to the next toward the slip of the new
// speeds (the midpoint of that interval) with the exponential of the relaxation (tire.hpp;
// stable and exact in steady state for any relaxation length, so the stiff tire transient of
// low friction needs no small step), at the friction of the position x + v h / 2
// and at normal loads from the acceleration extrapolated to that time from the last two steps
// (no algebraic loop between load transfer and tire forces). The loads are clamped with
// redistribution so that they are never negative and always sum to m g cos(grade). The shaft
// update is exactly power-consistent (see the notes in plant.cpp); the compliant shafts are
// implicit (trapezoidal) and the brakes' and the clutch's stick/slip is decided inside the
// step, so neither needs a small step. outputs() after a step therefore reports the tire
// force, friction, load and transient slip that act over the next step (the speeds and the
// position are those of the step's end).
// Default h = 2.5 ms, from the step-size study in tests/plant/test_scenarios.cpp: the relative
// error of v and every wheel speed at t = 10 s (open loop, PI driver) against a run at
// h = 1/16 ms is 4.7e-5 (split-mu) and 1.4e-3 (gravel), below the 9.1e-5 and 2.4e-3 of the
// first-order scheme at its default of 1 ms that this one replaced (issue 13: the same
// accuracy at 2.5 times the step). Second order on split-mu; on gravel the friction map's
// kinks and the loose-surface switch of the rolling resistance leave a first-order part.
//
// Compliant shafts (TruckParams propshaft_*, halfshaft_*): every driven wheel end is its own
// node, joined by a linear spring-damper (twist theta, torque k theta + c dtheta/dt) to a
// differential-side node (side gear + inner half shaft) that the differential constraints
// act on; the transmission output (shaft 0) is joined the same way to the input node of the
// first differential. The spring-dampers are integrated with the implicit trapezoidal rule
// (torque at the mean of the twists and twist rates of the step's two ends), folded into the
// reduced-coordinate update: with fixed h the matrices S (S^T (M + h/2 C + h^2/4 K) S)^-1 S^T
// of every lock set are constant and precomputed. The scheme conserves the spring energy
// exactly, so the energy balance closes to rounding with the spring potential and the damper
// dissipation included. Lock impacts act on the speeds only (the twists are continuous).
// PlantConfig::rigid_shafts restores the rigid driveline of the thesis (for comparison).
//
// Friction elements, each with an exact "would this step cross zero?" check inside the
// step (Karnopp-type stick/slip): a brake opposes the rotation of its wheel, holds it at
// rest while the torque needed to do so is within its capacity (stick) and never reverses
// it; the crank never turns backwards. The AMT clutch is locked (crank and gearbox input
// one shaft) while the torque it must transmit is within its capacity, slips with the
// capacity torque against the slip otherwise, and locks up again when the slip crosses
// zero (momentum-conserving, the loss is clutch dissipation). The idle governor's torque is
// a floor under the driver's request, so in gear it holds the engine at idle and the truck
// creeps (AMT "idle driving"). When the engine falls below idle to
// TruckParams::clutch_release_rpm (the governor cannot hold it), the AMT ramps the clutch
// open against a stall and keeps it open: the crank is then its own shaft under the idle
// governor (the AMT has taken engine control: the driver's request is ignored), and the
// driveline runs without the engine inertia.
// Below the first full-load curve point the engine torque is held at that point's value
// (assumption: the governor can pull the engine back up to idle).
//
// Locks follow the requests: a clutch closes after its engagement window (dog_clutch.hpp)
// and opens as soon as its request bit is dropped. force_locks() closes locks at once (by
// hand, skipping the window); keep their request bits set or the next step opens them.
//
// Known limitation: at standstill the transient slip relaxes with sigma / v_min (up to
// 1.2 s on dry asphalt), so a truck braked to a full stop rocks on its tires for a few
// seconds; the plant is meant for rolling trucks (v well above v_min = 0.5 m/s).
//
// step() is noexcept and allocation-free: the reduced-coordinate matrices of every lock set
// of the layout (with the clutch locked and open) are precomputed at construction.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "difflock/plant/actuators.hpp"
#include "difflock/plant/dog_clutch.hpp"
#include "difflock/plant/layout.hpp"
#include "difflock/plant/road.hpp"
#include "difflock/plant/truck_params.hpp"

namespace difflock::plant {

/// Bit k set = differential k of the layout locked (requested or engaged).
using LockMask = std::uint32_t;

/// Lock masks <-> driveline::LockSet (same differential indices).
LockMask to_mask(const driveline::LockSet& locks) noexcept;
driveline::LockSet to_lock_set(LockMask mask);

/// What the plant needs besides truck and road (chosen by the scenario / runner).
struct PlantConfig {
  std::string layout = "6x4";  ///< a built-in layout (ignored when `topology` is set)
  /// A custom driveline tree (driveline::from_config / load_layout); its own ratios and
  /// shaft inertias are used. Empty: the built-in `layout` with the truck's ratios.
  std::optional<driveline::Topology> topology;
  int gear = 9;         ///< 1-based, fixed during a run
  double h_s = 2.5e-3;  ///< plant step; the dead times should be multiples of it
  ClutchParams clutch{};
  double x0_m = 0.0;  ///< initial road position of the steer (front) axle
  /// Resistance switches (the power-balance test turns them off).
  bool grade_on = true;
  bool rolling_resistance_on = true;
  bool aero_on = true;
  /// Run the layout-generic step even where the unrolled 6x4 step applies (the tests
  /// check that both give the same bits).
  bool generic_step = false;
  /// Departure switch: the thesis's rigid driveline (no shaft compliance; every lock
  /// engagement a plastic impact of the whole driveline). Off by default.
  bool rigid_shafts = false;
};

/// Held inputs of one plant step.
struct PlantInput {
  double engine_request_Nm = 0.0;                     ///< at the transmission output (>= 0)
  std::array<double, kMaxWheels> brake_request_Nm{};  ///< per driven wheel (>= 0)
  LockMask lock_request = 0;
};

/// True plant signals after a step.
struct PlantOutputs {
  double t_s = 0.0;
  double x_m = 0.0;  ///< road position of the steer (front) axle
  double v_mps = 0.0;
  double a_mps2 = 0.0;  ///< acceleration over the last step
  int n_wheels = 0;
  int n_diffs = 0;
  std::array<double, kMaxWheels> omega_radps{};  ///< driven wheel speeds
  std::array<double, kMaxWheels> F_N{};          ///< longitudinal tire forces, |F| <= mu Fz
  std::array<double, kMaxWheels> Fz_N{};         ///< normal loads (>= 0)
  std::array<double, kMaxWheels> mu{};           ///< peak friction under each wheel
  std::array<double, kMaxWheels> slip{};         ///< transient slip k' (tire.hpp)
  std::array<double, kMaxWheels> T_brake_Nm{};   ///< applied brake torque magnitude (>= 0)
  /// Applied brake torque on the wheel shaft, signed (opposes the rotation or holds it).
  std::array<double, kMaxWheels> T_brake_signed_Nm{};
  /// Load on the undriven axles; with Fz_N it sums to m g cos(grade).
  double Fz_undriven_N = 0.0;
  /// Applied engine torque at the transmission output (crank torque i_g, the full-load
  /// limit with eta), including the idle governor's share.
  double T_engine_Nm = 0.0;
  double engine_limit_Nm = 0.0;    ///< full-load torque at the transmission output now
  double engine_speed_rpm = 0.0;   ///< crank speed (>= 0)
  bool clutch_engaged = true;      ///< AMT clutch locked (crank = i_g x transmission output)
  bool clutch_released = false;    ///< the AMT has opened (or is opening) the clutch for good
  double clutch_slip_radps = 0.0;  ///< crank speed minus i_g x transmission-output speed
  /// Torque the clutch transmits, referred to the transmission output like T_engine_Nm.
  double T_clutch_Nm = 0.0;
  /// The idle governor's torque request at the transmission output (0 above idle); the
  /// engine delivers at least this whatever the driver or the ECU request.
  double T_governor_Nm = 0.0;
  /// Torque in each half shaft (wheel i's, on the wheel in the drive direction), mean over
  /// the last step: spring + damper. Zero with PlantConfig::rigid_shafts.
  std::array<double, kMaxWheels> T_halfshaft_Nm{};
  /// Torque in the propeller shaft at the transmission output, mean over the last step.
  double T_propshaft_Nm = 0.0;
  double spring_energy_J = 0.0;          ///< potential energy in the twisted shafts now
  double work_damper_J = 0.0;            ///< cumulative shaft-damper dissipation (<= 0)
  double steer_wheel_speed_radps = 0.0;  ///< undriven wheels roll at v / r
  LockMask locks = 0;                    ///< engaged locks
  std::array<double, kMaxDiffs> speed_difference_radps{};  ///< per differential (clutch signal)
  double yaw_moment_Nm = 0.0;     ///< (2.2): w/2 (-F_left + F_right) summed over axles
  double shock_energy_J = 0.0;    ///< cumulative kinetic energy lost in lock impacts
  double kinetic_energy_J = 0.0;  ///< vehicle translation + all shafts and nodes
  double constraint_drift = 0.0;  ///< max |C w| / max|w| after the step
  // Cumulative work (J) for energy accounting.
  double work_engine_J = 0.0;
  double work_brake_J = 0.0;
  double work_tire_J = 0.0;        ///< on the wheels (-F r w) plus on the vehicle (F v)
  double work_resistance_J = 0.0;  ///< grade, rolling resistance, aero (<= 0 uphill)
  double work_clutch_J = 0.0;      ///< clutch slip and lock-up losses (<= 0)
  // Energy balance: (kinetic_energy_J + spring_energy_J)(t) - (...)(0) = work_engine_J
  //   + work_brake_J + work_tire_J + work_resistance_J + work_clutch_J + work_damper_J
  //   - shock_energy_J (to rounding).
};

enum class PlantStatus : std::uint8_t { ok, non_finite, stalled };
const char* to_string(PlantStatus s) noexcept;

class Plant {
 public:
  /// Design time: builds the layout, precomputes the lock-set matrices. Throws InputError
  /// for an unknown layout, a gear out of range or inconsistent parameters.
  Plant(const TruckParams& truck, const Road& road, const PlantConfig& cfg);

  /// Starts at speed v on the approach: all locks open, every wheel at its steady-state slip,
  /// tire forces and engine torque equal to the resistance (a = 0), actuators filled.
  /// Throws InputError when the engine cannot hold the speed.
  void init_steady_state(double v_mps);

  /// Advances by h. noexcept, allocation-free.
  PlantStatus step(const PlantInput& in) noexcept;

  /// Closes/opens locks at once by hand (plastic impact for closing ones, logged).
  void force_locks(LockMask locks) noexcept;

  /// All outputs of the current state (completes the derived ones on the first call after
  /// a step, so concurrent callers on one Plant must synchronize, like for step()).
  const PlantOutputs& outputs() const noexcept {
    if (derived_stale_) write_derived_outputs();
    return out_;
  }
  /// The outputs a closed loop reads after every step, without the derived ones: every
  /// field is current except engine_speed_rpm, clutch_slip_radps, steer_wheel_speed_radps,
  /// speed_difference_radps and kinetic_energy_J, which outputs() computes when asked for
  /// (they are functions of the state; computing them at every step cost ~5 % of a closed
  /// loop).
  const PlantOutputs& step_outputs() const noexcept { return out_; }
  /// Crank speed, rpm (= outputs().engine_speed_rpm, without computing the other derived
  /// outputs): the engine controller's own signal, which the ECU reads every tick.
  double engine_speed_rpm() const noexcept;
  const ClutchEventLog& clutch_events() const noexcept { return log_; }
  const DogClutch& clutch(int diff) const noexcept {
    return clutches_[static_cast<std::size_t>(diff)];
  }
  const DrivelineLayout& layout() const noexcept { return layout_; }
  const TruckParams& truck() const noexcept { return truck_; }
  const Road& road() const noexcept { return road_; }
  const PlantConfig& config() const noexcept { return cfg_; }
  double h_s() const noexcept { return cfg_.h_s; }
  double gear_ratio() const noexcept { return i_g_; }
  /// Engine + clutch inertia referred to the transmission output (J_crank i_g^2).
  double engine_inertia_at_output_kgm2() const noexcept { return J_e_out_; }
  /// Crank speed referred to the transmission output (crank / i_g), >= 0.
  double crank_speed_at_output_radps() const noexcept { return wc_; }
  /// Torque the driver needs at the transmission output to hold the initial speed.
  double steady_state_engine_torque_Nm() const noexcept { return T_ss_; }

  /// All shaft speeds (shaft coordinates; shaft 0 = transmission output; with compliant
  /// shafts layout().wheel_shaft are the wheel-end nodes, the half-shaft and propeller-shaft
  /// nodes follow the rigid tree's shafts). The shaft
  /// inertias, constraint matrices and null spaces are those of the current clutch state
  /// (shaft 0 carries the engine inertia while the clutch is locked).
  using ShaftVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxShafts, 1>;
  using ShaftMatrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxShafts, kMaxShafts>;
  const ShaftVector& shaft_speeds_radps() const noexcept { return omega_; }
  /// The differential-side node of driven wheel i's half shaft (its wheel shaft when rigid).
  int diff_side_shaft(int wheel) const noexcept { return wdiff_[static_cast<std::size_t>(wheel)]; }
  /// The node the first differential's input is (shaft 0 when rigid).
  int axle_side_propshaft() const noexcept {
    return nsp_ > 0 ? sp_b_[static_cast<std::size_t>(nsp_ - 1)] : 0;
  }
  const ShaftVector& shaft_inertias_kgm2() const noexcept { return J_; }
  /// Constraint matrix C (rows = constraints) of a lock set: C w = 0.
  const ShaftMatrix& constraint_matrix(LockMask locks) const noexcept;
  /// Null-space basis S of a lock set (w = S z).
  const ShaftMatrix& null_space(LockMask locks) const noexcept;

 private:
  struct LockSet {
    ShaftMatrix C;  ///< constraints
    ShaftMatrix S;  ///< null-space basis
    ShaftMatrix A;  ///< S (S^T M S)^-1 S^T: shaft accelerations per shaft torque
    ShaftMatrix P;  ///< A M: M-orthogonal projection onto the null space (impact)
    // The step's response A_h = S (S^T M_h S)^-1 S^T, M_h = M + h/2 C_d + h^2/4 K (the
    // springs and dampers in shaft coordinates), in the block form the step uses (see the
    // notes in plant.cpp): only the entries between a torque that can be non-zero and a
    // wheel's differential-side node (the wheel shaft when rigid); n = n_wheels.
    /// A_h(col_node_[i], col_node_[c]) at c * n + i (c = n: the engine side).
    std::array<double, (kMaxWheels + 1) * kMaxWheels> col{};
    /// A_h(col_node_[i], wheel node j) at j * n + i (= col for rigid shafts).
    std::array<double, kMaxWheels * kMaxWheels> brake{};
    /// h A_h(wheel node i, wheel node j) at j * n + i.
    std::array<double, kMaxWheels * kMaxWheels> wheel{};
    /// Per column with a free end (compliant shafts): g / (J_end + g) and h / (J_end + g),
    /// g = h c / 2 + h^2 k / 4 of the column's spring.
    std::array<double, kMaxWheels + 1> beta{}, hinv{};
  };
  /// The step for NS shafts, NW wheels, ND differentials known at compile time (the 6x4
  /// path, loops unrolled) or, with zeros, read from the layout (any tree). Both evaluate
  /// the same expressions in the same order: the results are bit-identical.
  template <int NS, int NW, int ND>
  PlantStatus step_n(const PlantInput& in) noexcept;
  template <int NS>
  double kinetic_energy_n() const noexcept;
  /// One driveline update from the speeds in `w_old` into omega_ with the torque `T0` on
  /// shaft 0 and the tire forces, then the stick/slip brake torques (capacities `cap`)
  /// written into `Tb`. Shared by both step paths (same expressions, same order).
  template <int NS, int NW>
  void advance_shafts(const LockSet& set, const double* w_old, double T0, const double* cap,
                      double* Tb) noexcept;
  const std::vector<LockSet>& current_sets() const noexcept {
    return clutch_locked_ ? sets_ : sets_open_;
  }
  void set_clutch_locked(bool locked) noexcept;
  /// Normal loads for the drive term a + g sin(alpha) (clamped with redistribution).
  void compute_loads(double drive) noexcept;
  template <int NW>  ///< NW wheels known at compile time (0: the layout's)
  void compute_loads_n(double drive) noexcept;
  /// Full-load torque at the transmission output for a transmission-output speed
  /// (TruckParams::full_load_torque_Nm * i_g * eta, searching from the last segment).
  double engine_limit_Nm(double omega_out_radps) const noexcept;
  void apply_locks(LockMask new_locks, double* loss_per_diff) noexcept;
  void update_outputs() noexcept;
  /// The vehicle-level outputs (after the per-wheel ones), shared by step_n and
  /// update_outputs; marks the derived outputs for write_derived_outputs().
  void write_vehicle_outputs(double yaw_force_sum_N) noexcept;
  /// Speed difference (clutch signal) of differential k from the per-wheel omega_radps.
  double speed_difference(int k) const noexcept;
  /// The outputs that are functions of the state alone (see step_outputs()).
  void write_derived_outputs() const noexcept;
  double kinetic_energy() const noexcept;
  /// Splits the wheel shafts and shaft 0 into compliant pairs (layout_ re-indexed).
  void add_shaft_compliance();
  double spring_energy() const noexcept;

  TruckParams truck_;
  Road road_;
  PlantConfig cfg_;
  DrivelineLayout layout_;
  double i_g_ = 1.0;
  double J_e_out_ = 0.0;
  double T_ss_ = 0.0;
  std::vector<LockSet> sets_;       ///< clutch locked: shaft 0 carries the engine inertia
  std::vector<LockSet> sets_open_;  ///< clutch slipping or open
  ShaftVector J_;                   ///< current (J_locked_ or J_open_)
  ShaftVector J_locked_, J_open_;
  ShaftVector omega_;
  ShaftVector tau_;
  LockMask locks_ = 0;
  double t_ = 0.0, x_ = 0.0, v_ = 0.0, a_ = 0.0;
  double sin_a_ = 0.0, cos_a_ = 1.0;  ///< grade (0 when grade_on is false)
  double crr_ = 0.0;  ///< rolling-resistance coefficient under the wheels (last step)
  std::array<double, kMaxWheels> F_{};
  std::array<double, kMaxWheels> Fz_{};
  std::array<double, kMaxWheels> kappa_{};  ///< transient slips (tire states)
  std::array<double, kMaxWheels> mu_{};     ///< friction under each wheel (last step)
  std::array<double, kMaxWheels> sigma_{};  ///< relaxation length of the last tire update
  /// Last slip_for_force_fraction() result per wheel (init_steady_state).
  struct SlipMemo {
    double B = 0.0, C = 0.0, E = 0.0, fraction = 0.0, kappa = 0.0;
    bool valid = false;
  };
  std::array<SlipMemo, kMaxWheels> slip_memo_{};
  // AMT clutch and idle governor.
  bool clutch_locked_ = true;
  bool releasing_ = false;      ///< the AMT is opening (or has opened) the clutch
  double engagement_ = 1.0;     ///< capacity fraction, 1 -> 0 while releasing
  double slip_sign_ = 1.0;      ///< direction of the slip torque (crank faster: +1)
  double wc_ = 0.0;             ///< crank speed referred to the transmission output
  double gov_int_rad_ = 0.0;    ///< idle-governor integral of the crank-speed error
  double governor_Nm_ = 0.0;    ///< governor torque request at the transmission output
  double cap_out_Nm_ = 0.0;     ///< full clutch capacity at the transmission output
  double idle_radps_ = 0.0;     ///< idle crank speed
  double release_radps_ = 0.0;  ///< clutch_release_rpm at the crank
  double half_patch_m_ = 0.0;   ///< half the tire contact length
  double start_m_ = 0.0;        ///< road distance where the section begins
  std::array<double, kMaxWheels> wheel_offset_m_{};
  std::array<double, kMaxWheels> fz_share_{};  ///< wheel's share of its group's load
  std::array<bool, kMaxWheels> fz_front_{};    ///< wheel belongs to the front (steer) group
  double weight_N_ = 0.0;                      ///< m g cos(alpha)
  double front_static_N_ = 0.0;                ///< static load of the front group
  double transfer_kg_ = 0.0;                   ///< front-to-rear load per (a + g sin alpha)
  double undriven_front_share_ = 0.0, undriven_rear_share_ = 0.0;
  std::array<int, kMaxWheels> wshaft_{};  ///< cached layout_.wheel_shaft
  std::array<int, kMaxWheels> wside_{};   ///< cached layout_.wheel_side
  std::array<int, kMaxWheels> wdiff_{};   ///< differential-side node of wheel i (= wshaft_ rigid)
  // Spring-dampers: spring j joins nodes sp_a_ (driven side) and sp_b_; twist theta = integral
  // of (w_a - w_b). Springs 0..nw-1 are the half shafts of wheels 0..nw-1, spring nw the
  // propeller shaft.
  int nsp_ = 0;
  std::array<int, kMaxSprings> sp_a_{}, sp_b_{};
  std::array<double, kMaxSprings> sp_k_{}, sp_c_{};
  std::array<double, kMaxSprings> sp_ceff_{};  ///< c + h k / 2 (start-of-step rate weight)
  std::array<double, kMaxSprings> theta_{};
  // Block structure of the shaft update: the columns are the nodes an external or spring
  // torque reaches once the free ends are eliminated (rigid: the wheel shafts, then shaft 0;
  // compliant: the differential-side nodes, then the propeller shaft's axle-side node).
  // The free ends (compliant: the wheel ends and shaft 0) are joined to the rest by one
  // spring each. The differentials' inputs follow from their outputs.
  std::array<int, kMaxWheels + 1> col_node_{};
  std::array<int, kMaxDiffs> diff_in_{};
  std::array<std::array<int, 2>, kMaxDiffs> diff_out_{};
  std::array<double, kMaxDiffs> diff_half_ratio_{};  ///< N / 2: w_in = N (w_o1 + w_o2) / 2
  int nw_ = 0, nd_ = 0;
  DelayLagActuator engine_;
  std::array<DelayLagActuator, kMaxWheels> brakes_{};
  std::array<DogClutch, kMaxDiffs> clutches_{};
  ClutchEventLog log_;
  mutable PlantOutputs out_;
  mutable bool derived_stale_ = false;  ///< write_derived_outputs() due before outputs()
  long long steps_ = 0;
  // Step constants precomputed at construction, each evaluated exactly as the step did.
  bool fixed_6x4_ = false;      ///< 12 nodes, 4 wheels, 3 differentials, 5 springs: unrolled step
  int loose_ = 0;               ///< wheels on a loose surface (last step)
  double grade_force_N_ = 0.0;  ///< m g sin(alpha) (used when grade_on)
  double aero_coeff_ = 0.0;     ///< rho CdA / 2 (used when aero_on)
  /// Rolling-resistance coefficient and crr m g cos(alpha) per number of loose wheels.
  std::array<double, kMaxWheels + 1> crr_by_loose_{}, roll_force_by_loose_N_{};
  mutable std::size_t curve_seg_ = 1;  ///< engine-curve segment of the last lookup
  /// Clutch-signal weights without the zero entries (same order): wheel index, weight.
  std::array<int, kMaxDiffs> dw_count_{};
  std::array<std::array<int, kMaxWheels>, kMaxDiffs> dw_wheel_{};
  std::array<std::array<double, kMaxWheels>, kMaxDiffs> dw_nz_weight_{};
};

}  // namespace difflock::plant
