#include "difflock/plant/plant.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <bit>
#include <cmath>

#include "difflock/common/error.hpp"
#include "difflock/plant/tire.hpp"

// Driveline dynamics in reduced coordinates.
// With shaft speeds w (n), diagonal inertia M, shaft torques tau and the constraints
// C w = 0 of a lock set, w = S z with S a basis of null(C), and d'Alembert gives
// (S^T M S) z' = S^T tau. In shaft coordinates w' = A tau with A = S (S^T M S)^-1 S^T,
// which keeps C w = 0 exactly (up to rounding) and does no work through the constraints.
// The explicit step w+ = w + h A tau then changes the kinetic energy by exactly
// h tau^T (w + w+)/2 because A^T M = P, the M-orthogonal projection onto null(C), and
// P w = w for admissible w: the discrete power balance holds to rounding. Every
// kProjectEvery steps w is projected back with P to remove accumulated rounding drift.
//
// A lock closing is a plastic impact: the generalized momentum S'^T M w is conserved and
// the new speeds are w+ = S' (S'^T M S')^-1 S'^T M w = P' w, the M-closest admissible
// speeds. The kinetic energy lost is the engagement shock energy.

namespace difflock::plant {

namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr long long kProjectEvery = 64;
/// Speed below which rolling resistance fades linearly (avoids a sign discontinuity).
constexpr double kRollingZeroSpeed_mps = 0.1;
/// Null-space threshold for the constraint matrices (entries are gear ratios of order 1).
constexpr double kKernelThreshold = 1e-10;
constexpr double kEngineRequestCeiling_Nm = 1e9;
}  // namespace

LockMask to_mask(const driveline::LockSet& locks) noexcept {
  return static_cast<LockMask>(locks.bits().to_ulong() & 0xFFFFFFFFUL);
}

driveline::LockSet to_lock_set(LockMask mask) {
  driveline::LockSet s;
  for (int k = 0; k < static_cast<int>(driveline::kMaxDifferentials); ++k) {
    if (mask & (LockMask{1} << k)) s.set(k);
  }
  return s;
}

const char* to_string(PlantStatus s) noexcept {
  switch (s) {
    case PlantStatus::ok:
      return "ok";
    case PlantStatus::non_finite:
      return "non_finite";
    case PlantStatus::stalled:
      return "stalled";
  }
  return "unknown";
}

Plant::Plant(const TruckParams& truck, const Road& road, const PlantConfig& cfg)
    : truck_(truck),
      road_(road),
      cfg_(cfg),
      layout_(cfg.topology ? make_layout(*cfg.topology, truck, false)
                           : make_layout(cfg.layout, truck)) {
  nw_ = layout_.n_wheels();
  nd_ = layout_.n_diffs();
  if (nw_ <= kMaxWheels) {
    for (int i = 0; i < nw_; ++i) {
      wshaft_[static_cast<std::size_t>(i)] = layout_.wheel_shaft[static_cast<std::size_t>(i)];
      wside_[static_cast<std::size_t>(i)] = layout_.wheel_side[static_cast<std::size_t>(i)];
    }
  }
  if (!(cfg.h_s > 0.0) || cfg.h_s > 0.01) {
    throw InputError({"", 0, "sim.h_s"}, "plant step must be in (0, 0.01] s");
  }
  i_g_ = truck.gear_ratio(cfg.gear);
  const double alpha = cfg.grade_on ? road.grade_rad() : 0.0;
  sin_a_ = std::sin(alpha);
  cos_a_ = std::cos(alpha);
  J_e_out_ = truck.engine_inertia_kgm2 * i_g_ * i_g_;
  const int ns = layout_.n_shafts;
  const int nd = layout_.n_diffs();
  if (ns > kMaxShafts || nd > kMaxDiffs || layout_.n_wheels() > kMaxWheels) {
    throw InputError("layout '" + layout_.name + "' exceeds the plant's fixed capacity");
  }
  J_.resize(ns);
  for (int s = 0; s < ns; ++s)
    J_[s] = layout_.shaft_inertia_kgm2[static_cast<std::size_t>(s)];
  J_[0] = J_e_out_;
  omega_ = ShaftVector::Zero(ns);
  tau_ = ShaftVector::Zero(ns);

  const Eigen::MatrixXd M = J_.asDiagonal();
  const LockMask n_sets = LockMask{1} << nd;
  sets_.resize(n_sets);
  for (LockMask mask = 0; mask < n_sets; ++mask) {
    const int rows = nd + std::popcount(mask);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(rows, ns);
    int row = 0;
    for (int k = 0; k < nd; ++k) {
      const Differential& d = layout_.diffs[static_cast<std::size_t>(k)];
      const int o0 = d.output_shaft[0], o1 = d.output_shaft[1];
      C(row, d.input_shaft) = 1.0;
      if (mask & (LockMask{1} << k)) {  // (2.7): w_in = N w_out1 = N w_out2
        C(row, o0) = -d.ratio;
        ++row;
        C(row, o0) = 1.0;
        C(row, o1) = -1.0;
      } else {  // (2.6): w_in = N (w_out1 + w_out2) / 2
        C(row, o0) = -0.5 * d.ratio;
        C(row, o1) = -0.5 * d.ratio;
      }
      ++row;
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(C);
    lu.setThreshold(kKernelThreshold);
    const Eigen::MatrixXd S = lu.kernel();
    const Eigen::MatrixXd R = S.transpose() * M * S;
    const Eigen::MatrixXd A = S * R.ldlt().solve(S.transpose());
    LockSet& set = sets_[mask];
    set.C = C;
    set.S = S;
    set.A = A;
    set.P = A * M;
    for (int c = 0; c <= nw_; ++c) {
      const int col = c == 0 ? 0 : wshaft_[static_cast<std::size_t>(c - 1)];
      for (int s = 0; s < ns; ++s)
        set.Acol[static_cast<std::size_t>(c * kMaxShafts + s)] = A(s, col);
    }
  }
  fixed_6x4_ = ns == 7 && nw_ == 4 && nd == 3;
  {
    const double m = truck.mass_kg, g = truck.gravity_mps2;
    grade_force_N_ = m * g * sin_a_;
    aero_coeff_ = 0.5 * truck.air_density_kgpm3 * truck.drag_area_m2;
    for (int loose = 0; loose <= nw_; ++loose) {
      const double crr =
          truck.rolling_resistance_paved +
          (truck.rolling_resistance_gravel - truck.rolling_resistance_paved) * loose / nw_;
      crr_by_loose_[static_cast<std::size_t>(loose)] = crr;
      roll_force_by_loose_N_[static_cast<std::size_t>(loose)] = crr * m * g * cos_a_;
    }
  }

  const double h = cfg.h_s;
  engine_ = DelayLagActuator(h, truck.engine_dead_time_s, truck.engine_lag_s, 0.0, 0.0,
                             kEngineRequestCeiling_Nm);
  for (auto& b : brakes_) {
    b = DelayLagActuator(h, truck.brake_dead_time_s, truck.brake_lag_s,
                         truck.brake_rate_limit_Nm_per_s, 0.0, truck.brake_capacity_Nm);
  }
  for (auto& c : clutches_)
    c = DogClutch(cfg.clutch);
  for (int k = 0; k < nd; ++k) {
    // Clutch signal: mean wheel speed of branch 0 minus branch 1, as weights.
    const Differential& d = layout_.diffs[static_cast<std::size_t>(k)];
    std::array<double, kMaxWheels> wk{};
    for (int b = 0; b < 2; ++b) {
      const double sign = b == 0 ? 1.0 : -1.0;
      for (int w : d.branch_wheels[b]) {
        wk[static_cast<std::size_t>(w)] += sign / static_cast<double>(d.branch_wheels[b].size());
      }
    }
    int n = 0;
    for (int i = 0; i < nw_; ++i) {
      if (wk[static_cast<std::size_t>(i)] == 0.0) continue;
      dw_wheel_[static_cast<std::size_t>(k)][static_cast<std::size_t>(n)] = i;
      dw_nz_weight_[static_cast<std::size_t>(k)][static_cast<std::size_t>(n)] =
          wk[static_cast<std::size_t>(i)];
      ++n;
    }
    dw_count_[static_cast<std::size_t>(k)] = n;
  }
  for (int i = 0; i < layout_.n_wheels(); ++i) {
    const int axle = layout_.wheel_axle[static_cast<std::size_t>(i)];
    wheel_offset_m_[static_cast<std::size_t>(i)] =
        layout_.axles[static_cast<std::size_t>(axle)].offset_m;
  }
  // Normal-load shares. Static loads: the front (steer) group carries steer_axle_load_kg per
  // axle, the driven rear group the rest. Pitch transfer dFz = m (a + g sin(alpha)) h_cg /
  // wheelbase moves load from the front group to the rear group, shared equally by the
  // axles of a group and equally left/right (a is the previous step's acceleration).
  {
    const double g = truck.gravity_mps2;
    int n_front = 0, n_rear = 0;
    for (const Axle& ax : layout_.axles)
      (ax.front_group ? n_front : n_rear)++;
    const double front_static = truck.steer_axle_load_kg * n_front;
    const double rear_static = truck.mass_kg - front_static;
    const double transfer = truck.mass_kg * truck.cg_height_m / truck.wheelbase_m;
    for (int i = 0; i < nw_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Axle& ax = layout_.axles[static_cast<std::size_t>(layout_.wheel_axle[k])];
      if (ax.front_group) {
        fz_static_N_[k] = 0.5 * front_static * g * cos_a_ / n_front;
        fz_transfer_kg_[k] = -0.5 * transfer / n_front;
      } else {
        fz_static_N_[k] = 0.5 * rear_static * g * cos_a_ / n_rear;
        fz_transfer_kg_[k] = 0.5 * transfer / n_rear;
      }
    }
  }
  update_outputs();
}

const Plant::ShaftMatrix& Plant::constraint_matrix(LockMask locks) const noexcept {
  return sets_[locks].C;
}
const Plant::ShaftMatrix& Plant::null_space(LockMask locks) const noexcept {
  return sets_[locks].S;
}

void Plant::update_loads() noexcept {
  // Fz = static share * g cos(alpha) +- transfer share * m (a + g sin(alpha)) h_cg / wheelbase,
  // with the per-wheel shares precomputed in the constructor (see there).
  const double drive = a_ + truck_.gravity_mps2 * sin_a_;
  for (int i = 0; i < nw_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    Fz_[k] = std::max(fz_static_N_[k] + fz_transfer_kg_[k] * drive, 0.0);
  }
}

void Plant::init_steady_state(double v_mps) {
  t_ = 0.0;
  x_ = cfg_.x0_m;
  v_ = v_mps;
  a_ = 0.0;
  locks_ = 0;
  steps_ = 0;
  log_.clear();
  for (auto& c : clutches_)
    c.set_engaged(false);
  out_ = PlantOutputs{};
  update_loads();
  const int nw = nw_;
  const double r = truck_.wheel_radius_m;
  const double g = truck_.gravity_mps2;
  int loose = 0;
  TrackPoint tps[kMaxWheels];
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    tps[k] = road_.at(x_ + wheel_offset_m_[k], wside_[k] == 0 ? Track::left : Track::right);
    loose += tps[k].loose ? 1 : 0;
  }
  const double crr =
      truck_.rolling_resistance_paved +
      (truck_.rolling_resistance_gravel - truck_.rolling_resistance_paved) * loose / nw;
  double R = 0.0;
  if (cfg_.grade_on) R += truck_.mass_kg * g * sin_a_;
  if (cfg_.rolling_resistance_on) {
    R += crr * truck_.mass_kg * g * cos_a_ * std::clamp(v_ / kRollingZeroSpeed_mps, -1.0, 1.0);
  }
  if (cfg_.aero_on) R += 0.5 * truck_.air_density_kgpm3 * truck_.drag_area_m2 * v_ * std::fabs(v_);
  // Open differentials split torque equally, so in steady state every driven wheel carries
  // the same force R / n and sits at the slip that produces it on its own surface and load.
  const double F = R / nw;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double cap = tps[k].mu * Fz_[k];
    if (!(cap > std::fabs(F))) {
      throw InputError("the approach cannot carry the steady-state tire force " +
                       std::to_string(F) + " N at wheel " + std::to_string(i + 1));
    }
    const Surface s{tps[k].B, tps[k].C, tps[k].E, tps[k].mu, tps[k].loose};
    const double frac = std::fabs(F) / cap;
    const double kappa = std::copysign(slip_for_force_fraction(s, frac), F);
    omega_[wshaft_[k]] = (v_ + kappa * std::max(std::fabs(v_), truck_.slip_min_speed_mps)) / r;
    F_[k] = F;
  }
  for (int k = nd_ - 1; k >= 0; --k) {  // children before parents
    const Differential& d = layout_.diffs[static_cast<std::size_t>(k)];
    omega_[d.input_shaft] = 0.5 * d.ratio * (omega_[d.output_shaft[0]] + omega_[d.output_shaft[1]]);
  }
  // Lossless constraints: engine power = wheel power in steady state.
  double wheel_power = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    wheel_power += F_[k] * r * omega_[wshaft_[k]];
  }
  const double T_out = omega_[0] != 0.0 ? wheel_power / omega_[0] : 0.0;
  const double drag_out = truck_.engine_drag_torque_Nm * i_g_;
  T_ss_ = T_out + drag_out;
  const double rpm = omega_[0] * i_g_ * 60.0 / kTwoPi;
  const double limit = truck_.full_load_torque_Nm(rpm) * i_g_ * truck_.gearbox_efficiency;
  if (T_ss_ > limit) {
    throw InputError("in gear " + std::to_string(cfg_.gear) + " the engine cannot hold " +
                     std::to_string(v_) + " m/s: needs " + std::to_string(T_ss_) +
                     " N m at the transmission output, has " + std::to_string(limit));
  }
  engine_.reset(T_ss_);
  for (auto& b : brakes_)
    b.reset(0.0);
  crr_ = crr;
  loose_ = loose;
  update_outputs();
  out_.T_engine_Nm = T_out;
  out_.engine_limit_Nm = limit;
}

void Plant::apply_locks(LockMask new_locks, double* loss_per_diff) noexcept {
  const LockMask closing = new_locks & ~locks_;
  // Close one lock at a time so the shock energy can be attributed; the composed result
  // equals the single projection onto the final set (nested M-orthogonal projections).
  for (int k = 0; k < nd_; ++k) {
    const LockMask bit = LockMask{1} << k;
    if (!(closing & bit)) continue;
    const double e0 = kinetic_energy();
    const LockMask next = locks_ | bit;
    const ShaftVector w = sets_[next].P * omega_;
    omega_ = w;
    locks_ = next;
    const double loss = e0 - kinetic_energy();
    out_.shock_energy_J += loss;
    if (loss_per_diff) loss_per_diff[k] = loss;
  }
  locks_ = new_locks;
}

void Plant::force_locks(LockMask locks) noexcept {
  double loss[kMaxDiffs] = {};
  const LockMask old = locks_;
  for (int k = 0; k < nd_; ++k) {
    clutches_[static_cast<std::size_t>(k)].set_engaged((locks & (LockMask{1} << k)) != 0);
  }
  apply_locks(locks, loss);
  for (int k = 0; k < nd_; ++k) {
    const LockMask bit = LockMask{1} << k;
    const double dw = out_.speed_difference_radps[static_cast<std::size_t>(k)];
    if ((locks & bit) && !(old & bit)) log_.push({t_, k, ClutchEventKind::engaged, dw, loss[k]});
    if (!(locks & bit) && (old & bit)) log_.push({t_, k, ClutchEventKind::released, dw, 0.0});
  }
  const double Te = out_.T_engine_Nm, limit = out_.engine_limit_Nm;
  update_outputs();
  out_.T_engine_Nm = Te;
  out_.engine_limit_Nm = limit;
}

double Plant::engine_limit_Nm(double omega_out_radps) const noexcept {
  // TruckParams::full_load_torque_Nm(rpm) * i_g * eta, the same expressions, starting the
  // segment search at the last segment (the speed moves little per step).
  const double rpm = omega_out_radps * i_g_ * 60.0 / kTwoPi;
  const std::vector<double>& x = truck_.engine_curve_rpm;
  const std::vector<double>& y = truck_.engine_curve_Nm;
  const std::size_t n = x.size();
  double T = 0.0;
  if (n == 0 || rpm < x.front() || rpm > x.back()) {
    T = 0.0;
  } else {
    std::size_t i = curve_seg_;
    // Segment i is the first with rpm <= x[i] (what the linear search returns).
    if (!(i >= 1 && i < n && rpm <= x[i] && (i == 1 || rpm > x[i - 1]))) {
      for (i = 1; i < n; ++i) {
        if (rpm <= x[i]) break;
      }
    }
    if (i < n) {
      curve_seg_ = i;
      const double s = (rpm - x[i - 1]) / (x[i] - x[i - 1]);
      T = y[i - 1] + s * (y[i] - y[i - 1]);
    } else {
      T = y.back();
    }
  }
  return T * i_g_ * truck_.gearbox_efficiency;
}

PlantStatus Plant::step(const PlantInput& in) noexcept {
  return fixed_6x4_ ? step_n<7, 4, 3>(in) : step_n<0, 0, 0>(in);
}

template <int NS>
double Plant::kinetic_energy_n() const noexcept {
  const int ns = NS > 0 ? NS : layout_.n_shafts;
  const double* J = J_.data();
  const double* w = omega_.data();
  double e = 0.5 * truck_.mass_kg * v_ * v_;
  for (int s = 0; s < ns; ++s)
    e += 0.5 * J[s] * w[s] * w[s];
  return e;
}

double Plant::kinetic_energy() const noexcept {
  return kinetic_energy_n<0>();
}

template <int NS, int NW, int ND>
PlantStatus Plant::step_n(const PlantInput& in) noexcept {
  const double h = cfg_.h_s;
  const double r = truck_.wheel_radius_m;
  const double m = truck_.mass_kg;
  const int nw = NW > 0 ? NW : nw_;
  const int ns = NS > 0 ? NS : layout_.n_shafts;
  const int nd = ND > 0 ? ND : nd_;
  double* w = omega_.data();

  // Actuators (held over the step).
  const double limit = engine_limit_Nm(w[0]);
  // Actuator outputs enter the step as the mean of their values at both ends (trapezoid:
  // second order for the smooth lag response instead of first order for a held value).
  const double engine_before = engine_.output();
  const double lagged = 0.5 * (engine_before + engine_.step(std::max(in.engine_request_Nm, 0.0)));
  const double Te = std::min(lagged, limit) - truck_.engine_drag_torque_Nm * i_g_;
  double Tb_applied[kMaxWheels];
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double brake_before = brakes_[k].output();
    const double Tb = 0.5 * (brake_before + brakes_[k].step(in.brake_request_Nm[k]));
    // Coulomb brake friction, regularized: full torque against the rotation above
    // brake_zero_speed, fading linearly to zero at standstill, so it can never reverse a
    // wheel (the stiffness T/(J w0) is kept well inside the explicit step's stability).
    Tb_applied[k] = -Tb * std::clamp(w[wshaft_[k]] / truck_.brake_zero_speed_radps, -1.0, 1.0);
    out_.T_brake_Nm[k] = std::fabs(Tb_applied[k]);
  }

  // Shaft torques and the driveline step.
  const LockSet& set = sets_[locks_];
  // Only the transmission output and the wheel shafts carry external torque, so the
  // update is a sum of 1 + n_wheels columns of A (no general matrix-vector product).
  double w_old[kMaxShafts];
  for (int s = 0; s < ns; ++s)
    w_old[s] = w[s];
  {
    const double* A = set.Acol.data();
    const double c0 = h * Te;
    for (int s = 0; s < ns; ++s)
      w[s] += c0 * A[s];
    for (int i = 0; i < nw; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double c = h * (Tb_applied[k] - F_[k] * r);
      const double* a = A + (i + 1) * kMaxShafts;
      for (int s = 0; s < ns; ++s)
        w[s] += c * a[s];
    }
  }
  if (++steps_ % kProjectEvery == 0) {
    const double scale = std::max(omega_.cwiseAbs().maxCoeff(), 1.0);
    out_.constraint_drift = (set.C * omega_).cwiseAbs().maxCoeff() / scale;
    const ShaftVector wp = set.P * omega_;
    omega_ = wp;
    w = omega_.data();
  }

  // Vehicle.
  double Ftot = 0.0;
  for (int i = 0; i < nw; ++i)
    Ftot += F_[static_cast<std::size_t>(i)];
  const double v_old = v_;
  double R = 0.0;
  if (cfg_.grade_on) R += grade_force_N_;
  if (cfg_.rolling_resistance_on) {
    R += roll_force_by_loose_N_[static_cast<std::size_t>(loose_)] *
         std::clamp(v_ / kRollingZeroSpeed_mps, -1.0, 1.0);
  }
  if (cfg_.aero_on) R += aero_coeff_ * v_ * std::fabs(v_);
  v_ += h * (Ftot - R) / m;
  x_ += h * v_;

  // Energy accounting (exact for this scheme, see the notes at the top).
  double wb = 0.0, wt = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int s = wshaft_[k];
    const double wm = 0.5 * (w_old[s] + w[s]);
    wb += Tb_applied[k] * wm;
    wt += -F_[k] * r * wm + F_[k] * 0.5 * (v_old + v_);
  }
  out_.work_engine_J += h * Te * 0.5 * (w_old[0] + w[0]);
  out_.work_brake_J += h * wb;
  out_.work_tire_J += h * wt;
  out_.work_resistance_J += -h * R * 0.5 * (v_old + v_);

  // Tires: loads with the previous step's acceleration, then the relaxation lag toward the
  // Magic Formula force at the new slip (exact exponential for a held target; one
  // exp per step, the time constant sigma / max(|v|, v_min) is the same for every tire).
  const double drive = a_ + truck_.gravity_mps2 * sin_a_;
  const double vabs = std::max(std::fabs(v_), truck_.slip_min_speed_mps);
  // Relaxation time constant sigma / max(|v|, v_min). The floor v_min keeps the lag in
  // front of the (then very stiff, damper-like) regularized slip at standstill; without
  // it the wheel/tire mode is unstable for the explicit step (h * Ck r^2 / (J v) >> 2).
  // Known limitation: after a full stop the lagged force (tau = 1.2 s) rocks the truck.
  const double rate = vabs / truck_.relaxation_length_m;
  const double blend = 1.0 - std::exp(-h * rate);  // exact for the held target
  int loose = 0;
  double yaw = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    Fz_[k] = std::max(fz_static_N_[k] + fz_transfer_kg_[k] * drive, 0.0);
    const TrackPoint tp =
        road_.at(x_ + wheel_offset_m_[k], wside_[k] == 0 ? Track::left : Track::right);
    loose += tp.loose ? 1 : 0;
    const double wk = w[wshaft_[k]];
    const double kappa = (r * wk - v_) / vabs;
    const double Fss = tp.mu * Fz_[k] * magic_formula_shape(tp.B, tp.C, tp.E, kappa);
    F_[k] += blend * (Fss - F_[k]);
    out_.slip[k] = kappa;
    out_.mu[k] = tp.mu;
    out_.omega_radps[k] = wk;
    out_.F_N[k] = F_[k];
    out_.Fz_N[k] = Fz_[k];
    yaw += (wside_[k] == 0 ? -F_[k] : F_[k]);
  }
  loose_ = loose;
  crr_ = crr_by_loose_[static_cast<std::size_t>(loose)];
  a_ = (v_ - v_old) / h;
  t_ += h;

  // Outputs (the per-wheel ones are written above).
  write_vehicle_outputs(yaw, w[0]);
  out_.kinetic_energy_J = kinetic_energy_n<NS>();
  out_.T_engine_Nm = Te;
  out_.engine_limit_Nm = limit;

  // Dog clutches on the wheel-speed differences.
  LockMask next = locks_;
  double dws[kMaxDiffs] = {};
  for (int k = 0; k < nd; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const LockMask bit = LockMask{1} << k;
    const bool request = (in.lock_request & bit) != 0;
    // An open clutch without a request stays open (update() would change nothing).
    if (!request && clutches_[kk].state() == ClutchState::open) continue;
    const ClutchState before = clutches_[kk].state();
    const double dw = out_.speed_difference_radps[kk];
    dws[kk] = dw;
    const int change = clutches_[kk].update(request, dw, h);
    const ClutchState after = clutches_[kk].state();
    if (change > 0) {
      next |= bit;
    } else if (change < 0) {
      next &= ~bit;
      log_.push({t_, k, ClutchEventKind::released, dw, 0.0});
    } else if (after != before && after == ClutchState::waiting_slow) {
      log_.push({t_, k, ClutchEventKind::tooth_on_tooth, dw, 0.0});
    } else if (after != before && after == ClutchState::waiting_fast) {
      log_.push({t_, k, ClutchEventKind::too_fast, dw, 0.0});
    }
  }
  if (next != locks_) {
    const LockMask closing = next & ~locks_;
    double loss[kMaxDiffs] = {};
    apply_locks(next, loss);
    for (int k = 0; k < nd; ++k) {
      if (closing & (LockMask{1} << k)) {
        log_.push({t_, k, ClutchEventKind::engaged, dws[static_cast<std::size_t>(k)],
                   loss[static_cast<std::size_t>(k)]});
      }
    }
    update_outputs();
    out_.T_engine_Nm = Te;
    out_.engine_limit_Nm = limit;
  }
  if (!std::isfinite(v_) || !std::isfinite(omega_[0])) return PlantStatus::non_finite;
  if (v_ <= 0.0) return PlantStatus::stalled;
  return PlantStatus::ok;
}

void Plant::write_vehicle_outputs(double yaw_force_sum_N, double omega_engine_radps) noexcept {
  out_.t_s = t_;
  out_.x_m = x_;
  out_.v_mps = v_;
  out_.a_mps2 = a_;
  out_.n_wheels = nw_;
  out_.n_diffs = nd_;
  out_.yaw_moment_Nm = 0.5 * truck_.track_width_m * yaw_force_sum_N;
  out_.engine_speed_rpm = omega_engine_radps * i_g_ * 60.0 / kTwoPi;
  out_.steer_wheel_speed_radps = v_ / truck_.wheel_radius_m;
  out_.locks = locks_;
  for (int k = 0; k < nd_; ++k) {
    // The zero weights are left out: adding +-0 to a sum that starts at +0 changes nothing.
    const auto kk = static_cast<std::size_t>(k);
    double dw = 0.0;
    for (int j = 0; j < dw_count_[kk]; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      dw += dw_nz_weight_[kk][jj] * out_.omega_radps[static_cast<std::size_t>(dw_wheel_[kk][jj])];
    }
    out_.speed_difference_radps[kk] = dw;
  }
}

void Plant::update_outputs() noexcept {
  const int nw = nw_;
  double yaw = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out_.omega_radps[k] = omega_[wshaft_[k]];
    out_.F_N[k] = F_[k];
    out_.Fz_N[k] = Fz_[k];
    yaw += (wside_[k] == 0 ? -F_[k] : F_[k]);
  }
  write_vehicle_outputs(yaw, omega_[0]);
  out_.kinetic_energy_J = kinetic_energy();
}

}  // namespace difflock::plant
