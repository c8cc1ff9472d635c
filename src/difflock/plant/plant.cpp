#include "difflock/plant/plant.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <bit>
#include <cmath>

#include "difflock/common/error.hpp"
#include "difflock/common/invariant.hpp"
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
//
// Compliant shafts add spring-dampers between nodes: with the incidence matrix D (one row per
// spring, +1 at its driven-side node a, -1 at b), twists theta, stiffnesses K and dampings Cd,
// the trapezoidal rule theta+ = theta + h D w_mid, w_mid = (w + w+)/2, with the spring torque
// D^T (K (theta + theta+)/2 + Cd D w_mid) gives, after eliminating w_mid,
//   w+ = w + h A_h (tau - D^T (K theta + (Cd + h/2 K) D w)),  A_h = S (S^T M_h S)^-1 S^T,
// M_h = M + h/2 D^T Cd D + h^2/4 D^T K D: the explicit update above with A_h for A and the
// start-of-step spring torque as one more external torque. Since w_mid^T M_h A_h = w_mid^T for
// admissible w_mid, the kinetic energy changes by h w_mid^T tau - h (D w_mid)^T (K theta_mid +
// Cd D w_mid), and the spring energy 1/2 theta^T K theta by h (D w_mid)^T K theta_mid: the
// balance closes to rounding with the damper loss h (D w_mid)^T Cd D w_mid.
//
// The step never forms A_h tau densely: most of A_h multiplies torques that are zero, and
// the free ends decouple. A free end f (a wheel end, shaft 0) is joined by one spring (g =
// h c / 2 + h^2 k / 4) to one constrained node a and to nothing else, so its row of M_h dw =
// h tau reads (J_f + g) dw_f - g dw_a = h tau_f: dw_f = (h tau_f + g dw_a) / (J_f + g).
// Eliminating it leaves the constrained nodes with the torque tau_a + beta tau_f on a, beta =
// g / (J_f + g), and the inertia J_f g / (J_f + g) added at a; the reduced A_h of that system
// equals the full A_h on the constrained rows and columns. Torque then reaches the
// constrained nodes only at the wheels' differential-side nodes and the propeller shaft's
// axle-side node (n_wheels + 1 columns), and only the differential-side rows are needed:
// every differential input follows from its outputs, w_in = N (w_o1 + w_o2) / 2, in every
// lock state. The update is thus an n_wheels x (n_wheels + 1) product, the tree pass and the
// free ends' back-substitution; the brakes' stick/slip iterates on the wheel ends alone (the
// n_wheels x n_wheels block of h A_h), and their final torques enter once.

namespace difflock::plant {

namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr long long kProjectEvery = 64;
/// Speed below which rolling resistance fades linearly (avoids a sign discontinuity).
constexpr double kRollingZeroSpeed_mps = 0.1;
/// Null-space threshold for the constraint matrices (entries are gear ratios of order 1).
constexpr double kKernelThreshold = 1e-10;
constexpr double kEngineRequestCeiling_Nm = 1e9;
/// Gauss-Seidel sweeps of the brake stick/slip solve and the torque change that ends it.
constexpr int kBrakeSweeps = 32;
constexpr double kBrakeTolerance_Nm = 1e-6;
bool same_bits(double a, double b) noexcept {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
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
    for (int i = 0; i < nw_; ++i)
      wdiff_[static_cast<std::size_t>(i)] = layout_.wheel_shaft[static_cast<std::size_t>(i)];
    if (!cfg.rigid_shafts) add_shaft_compliance();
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
  J_locked_.resize(ns);
  for (int s = 0; s < ns; ++s)
    J_locked_[s] = layout_.shaft_inertia_kgm2[static_cast<std::size_t>(s)];
  // Open clutch: shaft 0 is the gearbox output side alone (its layout inertia); locked, the
  // crank side (engine, flywheel, clutch) referred through the gear is added to it.
  J_open_ = J_locked_;
  J_locked_[0] += J_e_out_;
  J_ = J_locked_;
  omega_ = ShaftVector::Zero(ns);
  tau_ = ShaftVector::Zero(ns);

  const double h_step = cfg.h_s;
  for (int j = 0; j < nsp_; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    sp_ceff_[jj] = sp_c_[jj] + 0.5 * h_step * sp_k_[jj];
  }
  // Block structure of the update (see the notes at the top): the columns (the nodes a
  // torque reaches once the free ends are eliminated), their free ends, the differentials.
  std::array<int, kMaxWheels + 1> end_node{};
  for (int c = 0; c <= nw_; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    if (nsp_ > 0) {
      // Half shaft c joins its differential-side node (a) to the wheel end (b); the
      // propeller shaft joins shaft 0 (a, the free end) to the axle-side node (b).
      col_node_[cc] = c < nw_ ? sp_a_[cc] : sp_b_[cc];
      end_node[cc] = c < nw_ ? sp_b_[cc] : sp_a_[cc];
      // The numbering of add_shaft_compliance that the step indexes directly.
      DIFFLOCK_INVARIANT(c == nw_ || end_node[cc] == ns - nw_ + c);
    } else {
      col_node_[cc] = c < nw_ ? wshaft_[cc] : 0;
    }
  }
  for (int k = 0; k < nd; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const Differential& d = layout_.diffs[kk];
    diff_in_[kk] = d.input_shaft;
    diff_out_[kk] = {d.output_shaft[0], d.output_shaft[1]};
    diff_half_ratio_[kk] = 0.5 * d.ratio;
    // Pre-order (topology.hpp): a differential's input is fed by an earlier one or shaft 0,
    // so going backwards every output is known before the input it drives.
    DIFFLOCK_INVARIANT(k == 0 || d.input_shaft != 0);
  }
  const LockMask n_sets = LockMask{1} << nd;
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::MatrixXd M = (pass == 0 ? J_locked_ : J_open_).asDiagonal();
    std::vector<LockSet>& sets = pass == 0 ? sets_ : sets_open_;
    sets.resize(n_sets);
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
      Eigen::MatrixXd Mh = M;
      for (int j = 0; j < nsp_; ++j) {
        const auto jj = static_cast<std::size_t>(j);
        const double g = 0.5 * h_step * sp_c_[jj] + 0.25 * h_step * h_step * sp_k_[jj];
        const int a = sp_a_[jj], b = sp_b_[jj];
        Mh(a, a) += g;
        Mh(b, b) += g;
        Mh(a, b) -= g;
        Mh(b, a) -= g;
      }
      const Eigen::MatrixXd Rh = S.transpose() * Mh * S;
      const Eigen::MatrixXd Ah = S * Rh.ldlt().solve(S.transpose());
      LockSet& set = sets[mask];
      set.C = C;
      set.S = S;
      set.A = A;
      set.P = A * M;
      // The rows the step needs: the columns' wheel-side nodes (differential-side nodes, the
      // wheel shafts when rigid); every other constrained node follows from them.
      for (int c = 0; c <= nw_; ++c) {
        const int node = col_node_[static_cast<std::size_t>(c)];
        for (int i = 0; i < nw_; ++i) {
          set.col[static_cast<std::size_t>(c * nw_ + i)] =
              Ah(col_node_[static_cast<std::size_t>(i)], node);
        }
      }
      for (int j = 0; j < nw_; ++j) {
        const int node = wshaft_[static_cast<std::size_t>(j)];
        for (int i = 0; i < nw_; ++i) {
          set.brake[static_cast<std::size_t>(j * nw_ + i)] =
              Ah(col_node_[static_cast<std::size_t>(i)], node);
          set.wheel[static_cast<std::size_t>(j * nw_ + i)] =
              h_step * Ah(wshaft_[static_cast<std::size_t>(i)], node);
        }
      }
      for (int c = 0; c <= nw_ && nsp_ > 0; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        const int e = end_node[cc];
        const double g = 0.5 * h_step * sp_c_[cc] + 0.25 * h_step * h_step * sp_k_[cc];
        set.beta[cc] = g / (M(e, e) + g);
        set.hinv[cc] = h_step / (M(e, e) + g);
        // The elimination is exact: a free end answers a torque on any column through its
        // own column node only, A_h(end, col) = beta A_h(col node, col), and its own torque
        // with A_h(end, end) = 1 / (J + g) + beta^2 A_h(col node, col node).
#if DIFFLOCK_INVARIANTS_ENABLED
        for (int c2 = 0; c2 <= nw_; ++c2) {
          const int n2 = col_node_[static_cast<std::size_t>(c2)];
          DIFFLOCK_INVARIANT(std::fabs(Ah(e, n2) - set.beta[cc] * Ah(col_node_[cc], n2)) <=
                             1e-9 * Ah.cwiseAbs().maxCoeff());
        }
        DIFFLOCK_INVARIANT(
            std::fabs(Ah(e, e) - set.hinv[cc] / h_step -
                      set.beta[cc] * set.beta[cc] * Ah(col_node_[cc], col_node_[cc])) <=
            1e-9 * Ah.cwiseAbs().maxCoeff());
#endif
      }
    }
  }
  {
    const double to_radps = kTwoPi / 60.0;
    idle_radps_ = truck.engine_idle_rpm * to_radps;
    release_radps_ = truck.clutch_release_rpm * to_radps;
    cap_out_Nm_ = truck.clutch_capacity_Nm * i_g_ * truck.gearbox_efficiency;
    half_patch_m_ = 0.5 * truck.tire_contact_length_m;
    start_m_ = road.start_m();
  }
  fixed_6x4_ = ns == 12 && nw_ == 4 && nd == 3 && nsp_ == 5;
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
    int n_front = 0, n_rear = 0, undriven_front = 0, undriven_rear = 0;
    for (const Axle& ax : layout_.axles) {
      (ax.front_group ? n_front : n_rear)++;
      if (!ax.driven) (ax.front_group ? undriven_front : undriven_rear)++;
    }
    weight_N_ = truck.mass_kg * g * cos_a_;
    front_static_N_ = n_rear > 0 ? truck.steer_axle_load_kg * n_front * g * cos_a_ : weight_N_;
    transfer_kg_ =
        n_front > 0 && n_rear > 0 ? truck.mass_kg * truck.cg_height_m / truck.wheelbase_m : 0.0;
    undriven_front_share_ = n_front > 0 ? static_cast<double>(undriven_front) / n_front : 0.0;
    undriven_rear_share_ = n_rear > 0 ? static_cast<double>(undriven_rear) / n_rear : 0.0;
    for (int i = 0; i < nw_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Axle& ax = layout_.axles[static_cast<std::size_t>(layout_.wheel_axle[k])];
      fz_front_[k] = ax.front_group;
      fz_share_[k] = 0.5 / (ax.front_group ? n_front : n_rear);
    }
  }
  compute_loads(truck.gravity_mps2 * sin_a_);
  update_outputs();
}

void Plant::add_shaft_compliance() {
  // Wheel i: its shaft becomes the differential-side node (the constraints keep acting on
  // it), a new node carries the wheel end; shaft 0 keeps the gearbox side, a new node becomes
  // the input of the differential(s) it fed. Numbering: the propeller shaft's axle-side node
  // right after the rigid tree's shafts, then the wheel ends, so that wheel i's end is node
  // n_shafts - n_wheels + i (the unrolled step indexes it as a constant).
  DrivelineLayout& L = layout_;
  const TruckParams& p = truck_;
  const int prop = L.n_shafts++;
  L.shaft_inertia_kgm2.push_back(p.propshaft_end_inertia_kgm2);
  L.shaft_inertia_kgm2[0] += p.propshaft_end_inertia_kgm2;
  for (Differential& d : L.diffs) {
    if (d.input_shaft == 0) d.input_shaft = prop;
  }
  for (int i = 0; i < nw_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int diff_side = L.wheel_shaft[k];
    const int node = L.n_shafts++;
    L.shaft_inertia_kgm2.push_back(L.shaft_inertia_kgm2[static_cast<std::size_t>(diff_side)]);
    L.shaft_inertia_kgm2[static_cast<std::size_t>(diff_side)] = p.halfshaft_diff_side_inertia_kgm2;
    L.wheel_shaft[k] = node;
    sp_a_[k] = diff_side;
    sp_b_[k] = node;
    sp_k_[k] = p.halfshaft_stiffness_Nm_per_rad;
    sp_c_[k] = p.halfshaft_damping_Nms_per_rad;
  }
  const auto j = static_cast<std::size_t>(nw_);
  sp_a_[j] = 0;
  sp_b_[j] = prop;
  sp_k_[j] = p.propshaft_stiffness_Nm_per_rad;
  sp_c_[j] = p.propshaft_damping_Nms_per_rad;
  nsp_ = nw_ + 1;
}

double Plant::spring_energy() const noexcept {
  double e = 0.0;
  for (int j = 0; j < nsp_; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    e += 0.5 * sp_k_[jj] * theta_[jj] * theta_[jj];
  }
  return e;
}

const Plant::ShaftMatrix& Plant::constraint_matrix(LockMask locks) const noexcept {
  return current_sets()[locks].C;
}
const Plant::ShaftMatrix& Plant::null_space(LockMask locks) const noexcept {
  return current_sets()[locks].S;
}

void Plant::compute_loads(double drive) noexcept {
  compute_loads_n<0>(drive);
}

template <int NW>
void Plant::compute_loads_n(double drive) noexcept {
  // The front group's load falls with the transfer; clamping it to [0, W] and giving the
  // rear group the rest keeps every load >= 0 and the sum W = m g cos(alpha) for any CG
  // height (a lifted front group puts the whole weight on the rear group and vice versa).
  const double front = std::clamp(front_static_N_ - transfer_kg_ * drive, 0.0, weight_N_);
  const double rear = weight_N_ - front;
  const int nw = NW > 0 ? NW : nw_;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    Fz_[k] = (fz_front_[k] ? front : rear) * fz_share_[k];
  }
  out_.Fz_undriven_N = front * undriven_front_share_ + rear * undriven_rear_share_;
}

void Plant::set_clutch_locked(bool locked) noexcept {
  clutch_locked_ = locked;
  J_ = locked ? J_locked_ : J_open_;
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
  set_clutch_locked(true);
  releasing_ = false;
  engagement_ = 1.0;
  slip_sign_ = 1.0;
  gov_int_rad_ = 0.0;
  compute_loads(truck_.gravity_mps2 * sin_a_);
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
    // Every run of a scenario starts from the same state: reuse the search's result for the
    // same bits of (B, C, E, fraction) (it is a pure function of them).
    SlipMemo& memo = slip_memo_[k];
    if (!(memo.valid && same_bits(memo.B, s.B) && same_bits(memo.C, s.C) &&
          same_bits(memo.E, s.E) && same_bits(memo.fraction, frac))) {
      memo = {s.B, s.C, s.E, frac, slip_for_force_fraction(s, frac), true};
    }
    const double kappa = std::copysign(memo.kappa, F);
    omega_[wshaft_[k]] = (v_ + kappa * std::max(std::fabs(v_), truck_.slip_min_speed_mps)) / r;
    omega_[wdiff_[k]] = omega_[wshaft_[k]];
    // Steady state: the transient slip equals the slip, the force is its Magic Formula value
    // (= F to the bisection's precision).
    kappa_[k] = kappa;
    sigma_[k] = tps[k].B * tps[k].C * tps[k].mu * Fz_[k] / truck_.tire_longitudinal_stiffness_Npm;
    mu_[k] = tps[k].mu;
    F_[k] = tps[k].mu * Fz_[k] * magic_formula_shape(s.B, s.C, s.E, kappa);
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
  if (nsp_ > 0) omega_[0] = omega_[sp_b_[static_cast<std::size_t>(nw)]];
  const double T_out = omega_[0] != 0.0 ? wheel_power / omega_[0] : 0.0;
  // The shafts are twisted to carry the steady torques (no twist rate, no damper torque).
  theta_.fill(0.0);
  for (int j = 0; j < nsp_; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double T = j < nw ? F_[jj] * r : T_out;
    theta_[jj] = T / sp_k_[jj];
  }
  const double drag_out = truck_.engine_drag_torque_Nm * i_g_;
  T_ss_ = T_out + drag_out;
  wc_ = omega_[0];
  const double rpm = omega_[0] * i_g_ * 60.0 / kTwoPi;
  if (rpm < truck_.clutch_release_rpm) {
    throw InputError("in gear " + std::to_string(cfg_.gear) + " the engine turns " +
                     std::to_string(rpm) + " rpm at " + std::to_string(v_) +
                     " m/s, below truck.clutch_release_rpm: the AMT would open the clutch");
  }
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
  for (int j = 0; j < nsp_; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    (j < nw ? out_.T_halfshaft_Nm[jj] : out_.T_propshaft_Nm) = sp_k_[jj] * theta_[jj];
  }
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
    const ShaftVector w = current_sets()[next].P * omega_;
    omega_ = w;
    locks_ = next;
    const double loss = e0 - kinetic_energy();
    out_.shock_energy_J += loss;
    if (loss_per_diff) loss_per_diff[k] = loss;
  }
  locks_ = new_locks;
  if (clutch_locked_) wc_ = omega_[0];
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
    const double dw = outputs().speed_difference_radps[static_cast<std::size_t>(k)];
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
  if (n == 0 || rpm > x.back() || !(rpm > 0.0)) {
    T = 0.0;
  } else if (rpm < x.front()) {
    T = y.front();  // held below the curve (see the header)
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
  return fixed_6x4_ && !cfg_.generic_step ? step_n<12, 4, 3>(in) : step_n<0, 0, 0>(in);
}

template <int NS>
double Plant::kinetic_energy_n() const noexcept {
  const int ns = NS > 0 ? NS : layout_.n_shafts;
  const double* J = J_.data();
  const double* w = omega_.data();
  double e = 0.5 * truck_.mass_kg * v_ * v_;
  for (int s = 0; s < ns; ++s)
    e += 0.5 * J[s] * w[s] * w[s];
  if (!clutch_locked_) e += 0.5 * J_e_out_ * wc_ * wc_;  // the crank on its own
  return e;
}

double Plant::kinetic_energy() const noexcept {
  return kinetic_energy_n<0>();
}

template <int NS, int NW>
void Plant::advance_shafts(const LockSet& set, const double* w_old, double T0, const double* cap,
                           double* Tb) noexcept {
  const double h = cfg_.h_s;
  const double r = truck_.wheel_radius_m;
  const int nw = NW > 0 ? NW : nw_;
  const int nd = nd_;
  // The unrolled path is the compliant 6x4; wheel i's end is node ns - nw + i there.
  const bool compliant = NS > 0 || nsp_ > 0;
  const int ne = (NS > 0 ? NS : layout_.n_shafts) - nw;
  // Column torques tau' (the free ends eliminated: a free end passes on the share beta of
  // its own torque) and the free ends' own torques te (see the notes at the top). A half
  // shaft's torque T = k theta + (c + h k / 2)(w_a - w_b) acts with -T on its
  // differential-side node and +T on the wheel end; the propeller shaft's with -T on shaft 0
  // and +T on the axle-side node.
  double tc[kMaxWheels + 1], te[kMaxWheels + 1];
  bool braking = false;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    Tb[k] = 0.0;
    braking = braking || cap[k] > 0.0;
  }
  if (compliant) {
    for (int i = 0; i < nw; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double T = sp_k_[k] * theta_[k] + sp_ceff_[k] * (w_old[sp_a_[k]] - w_old[ne + i]);
      te[k] = T - F_[k] * r;
      tc[k] = set.beta[k] * te[k] - T;
    }
    const auto p = static_cast<std::size_t>(nw);
    const double T = sp_k_[p] * theta_[p] + sp_ceff_[p] * (w_old[0] - w_old[sp_b_[p]]);
    te[p] = T0 - T;
    tc[p] = set.beta[p] * te[p] + T;
  } else {
    for (int i = 0; i < nw; ++i)
      tc[static_cast<std::size_t>(i)] = -F_[static_cast<std::size_t>(i)] * r;
    tc[static_cast<std::size_t>(nw)] = T0;
  }
  // Speed changes of the wheels' differential-side nodes (the wheel shafts when rigid),
  // summed in a local array over the 1 + n_wheels columns of A_h that carry torque.
  double ds[kMaxWheels];
  for (int i = 0; i < nw; ++i)
    ds[i] = 0.0;
  for (int c = 0; c <= nw; ++c) {
    const double hc = h * tc[static_cast<std::size_t>(c)];
    const double* a = set.col.data() + c * nw;
    for (int i = 0; i < nw; ++i)
      ds[i] += hc * a[i];
  }
  if (braking) {
    // Friction brakes, stick/slip inside the step. Wheel i's end-of-step speed is affine in
    // its brake torque with slope W_ii = h A_h(i, i) > 0, so the torque that brings it
    // exactly to rest is T* = -(speed without its brake) / W_ii. Clamped to +-capacity this
    // is the Karnopp law with the zero-crossing decided inside the step: a wheel that the
    // full capacity cannot stop slips with the capacity against its motion, one that it can
    // stop ends the step at rest (stick), and the torque never exceeds what holds it there,
    // so a brake never reverses a wheel. The wheels are coupled through the differentials
    // (and their half shafts), so the torques are found by projected Gauss-Seidel over the
    // braked wheels on the wheels' own speeds (W = h A_h among the wheel nodes; converges
    // for the positive semi-definite A_h); the final torques then act on every node at
    // once, so w is consistent with them and power-exact whatever the iterate.
    double ww[kMaxWheels];
    for (int i = 0; i < nw; ++i) {
      const auto k = static_cast<std::size_t>(i);
      ww[k] = compliant ? w_old[ne + i] + set.hinv[k] * te[k] + set.beta[k] * ds[k]
                        : w_old[wdiff_[k]] + ds[k];
    }
    const double* W = set.wheel.data();
    for (int sweep = 0; sweep < kBrakeSweeps; ++sweep) {
      double change = 0.0;
      for (int i = 0; i < nw; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!(cap[k] > 0.0)) continue;
        const double* a = W + i * nw;
        const double g = a[i];
        const double T = std::clamp(-(ww[k] - g * Tb[k]) / g, -cap[k], cap[k]);
        const double dT = T - Tb[k];
        if (dT == 0.0) continue;
        Tb[k] = T;
        for (int j = 0; j < nw; ++j)
          ww[j] += dT * a[j];
        change = std::max(change, std::fabs(dT));
      }
      if (change <= kBrakeTolerance_Nm) break;
    }
    const double* B = set.brake.data();
    for (int j = 0; j < nw; ++j) {
      const auto k = static_cast<std::size_t>(j);
      if (Tb[k] == 0.0) continue;
      const double hb = h * Tb[k];
      const double* a = B + j * nw;
      for (int i = 0; i < nw; ++i)
        ds[i] += hb * a[i];
    }
  }
  // The constrained nodes: the differential-side nodes, then every differential's input
  // from its outputs, children before parents (w_in = N (w_o1 + w_o2) / 2 holds in every
  // lock state, (2.6) and (2.7), and A_h maps into the admissible speeds).
  double dn[kMaxShafts];
  double* w = omega_.data();
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int s = wdiff_[k];
    dn[s] = ds[k];
    w[s] = w_old[s] + ds[k];
  }
  for (int q = nd - 1; q >= 0; --q) {
    const auto qq = static_cast<std::size_t>(q);
    const int in = diff_in_[qq];
    dn[in] = diff_half_ratio_[qq] * (dn[diff_out_[qq][0]] + dn[diff_out_[qq][1]]);
    w[in] = w_old[in] + dn[in];
  }
  if (compliant) {
    // The free ends from their own torques and their column node's speed change.
    for (int i = 0; i < nw; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const int e = ne + i;
      w[e] = w_old[e] + set.hinv[k] * (te[k] + Tb[k]) + set.beta[k] * ds[k];
    }
    const auto p = static_cast<std::size_t>(nw);
    w[0] = w_old[0] + set.hinv[p] * te[p] + set.beta[p] * dn[sp_b_[p]];
  }
}

template <int NS, int NW, int ND>
PlantStatus Plant::step_n(const PlantInput& in) noexcept {
  const double h = cfg_.h_s;
  const double r = truck_.wheel_radius_m;
  const double m = truck_.mass_kg;
  const int nw = NW > 0 ? NW : nw_;
  const int ns = NS > 0 ? NS : layout_.n_shafts;
  const int nd = ND > 0 ? ND : nd_;
  const double eta_ig = i_g_ * truck_.gearbox_efficiency;

  // AMT: once the crank falls to the release speed the clutch ramps open, for good.
  if (!releasing_ && wc_ * i_g_ < release_radps_) releasing_ = true;
  if (releasing_ && engagement_ > 0.0) {
    engagement_ = truck_.clutch_release_time_s > 0.0
                      ? std::max(engagement_ - h / truck_.clutch_release_time_s, 0.0)
                      : 0.0;
  }
  const double cap = cap_out_Nm_ * engagement_;

  // Engine with the idle governor: a PI on crank speed toward idle (clamping anti-windup),
  // its torque a floor under the driver's request; with the clutch released the AMT holds
  // the engine at idle (governor only).
  const double limit = engine_limit_Nm(wc_);
  {
    const double kp = truck_.idle_governor_kp_Nm_per_radps;
    const double ki = truck_.idle_governor_ki_Nm_per_rad;
    const double limit_crank = limit / eta_ig;
    const double err = idle_radps_ - wc_ * i_g_;
    gov_int_rad_ = std::clamp(gov_int_rad_ + err * h, 0.0, ki > 0.0 ? limit_crank / ki : 0.0);
    governor_Nm_ = std::clamp(kp * err + ki * gov_int_rad_, 0.0, limit_crank) * eta_ig;
  }
  const double engine_request =
      releasing_ ? governor_Nm_ : std::max(std::max(in.engine_request_Nm, 0.0), governor_Nm_);
  // Actuator outputs enter the step as the mean of their values at both ends (trapezoid:
  // second order for the smooth lag response instead of first order for a held value).
  const double engine_before = engine_.output();
  const double lagged = 0.5 * (engine_before + engine_.step(engine_request));
  const double Te = std::min(lagged, limit) - truck_.engine_drag_torque_Nm * i_g_;
  double cap_b[kMaxWheels], Tb[kMaxWheels];
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double brake_before = brakes_[k].output();
    cap_b[k] = 0.5 * (brake_before + brakes_[k].step(in.brake_request_Nm[k]));
  }

  // Driveline and clutch. Locked, the crank is part of shaft 0 and the clutch carries
  // T_c = T_e - J_e dw0/dt; when that exceeds the capacity the clutch breaks away and the
  // step is redone with the clutch slipping (capacity torque in the direction it needed).
  double* w = omega_.data();
  double w_old[kMaxShafts];
  for (int s = 0; s < ns; ++s)
    w_old[s] = w[s];
  const double wc_old = wc_;
  double Tc = 0.0;
  if (clutch_locked_) {
    advance_shafts<NS, NW>(sets_[locks_], w_old, Te, cap_b, Tb);
    Tc = Te - J_e_out_ * (w[0] - w_old[0]) / h;
    if (std::fabs(Tc) > cap) {
      slip_sign_ = Tc > 0.0 ? 1.0 : -1.0;
      set_clutch_locked(false);
      Tc = slip_sign_ * cap;
      advance_shafts<NS, NW>(sets_open_[locks_], w_old, Tc, cap_b, Tb);
    }
  } else {
    const double slip0 = wc_old - w_old[0];
    if (slip0 != 0.0) slip_sign_ = slip0 > 0.0 ? 1.0 : -1.0;
    Tc = slip_sign_ * cap;
    advance_shafts<NS, NW>(sets_open_[locks_], w_old, Tc, cap_b, Tb);
  }
  double Te_applied = Te;
  bool lock_up = false;
  if (clutch_locked_) {
    wc_ = w[0];
  } else {
    // The crank on its own; engine friction holds it at rest rather than reversing it.
    const double wc_new = wc_old + h * (Te - Tc) / J_e_out_;
    if (wc_new < 0.0) {
      wc_ = 0.0;
      Te_applied = Tc - J_e_out_ * wc_old / h;
    } else {
      wc_ = wc_new;
    }
    lock_up = cap > 0.0 && slip_sign_ * (wc_ - w[0]) <= 0.0;  // the slip reached zero
  }
  // Shaft twists (trapezoidal), their energy and the damper loss; the torques are the step
  // means.
  double spring_J = 0.0;
  {
    const int nsp = NS > 0 ? NW + 1 : nsp_;
    double wd = 0.0, es = 0.0;
    for (int j = 0; j < nsp; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const int a = sp_a_[jj], b = sp_b_[jj];
      const double rate = 0.5 * (w_old[a] + w[a]) - 0.5 * (w_old[b] + w[b]);
      const double th = theta_[jj] + h * rate;
      const double T = sp_k_[jj] * 0.5 * (theta_[jj] + th) + sp_c_[jj] * rate;
      wd += sp_c_[jj] * rate * rate;
      es += 0.5 * sp_k_[jj] * th * th;
      theta_[jj] = th;
      if (j < nw) {
        out_.T_halfshaft_Nm[jj] = T;
      } else {
        out_.T_propshaft_Nm = T;
      }
    }
    out_.work_damper_J -= h * wd;
    spring_J = es;
  }
  const LockSet& set = current_sets()[locks_];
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
  // The resistance at the middle of the step (v extrapolated with the last step's
  // acceleration) and the position by the trapezoidal rule: second order, like the tires.
  const double v_old = v_;
  const double v_mid = v_ + 0.5 * h * a_;
  double R = 0.0;
  if (cfg_.grade_on) R += grade_force_N_;
  if (cfg_.rolling_resistance_on) {
    R += roll_force_by_loose_N_[static_cast<std::size_t>(loose_)] *
         std::clamp(v_mid / kRollingZeroSpeed_mps, -1.0, 1.0);
  }
  if (cfg_.aero_on) R += aero_coeff_ * v_mid * std::fabs(v_mid);
  v_ += h * (Ftot - R) / m;
  x_ += h * 0.5 * (v_old + v_);

  // Energy accounting (exact for this scheme, see the notes at the top).
  double wb = 0.0, wt = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int s = wshaft_[k];
    const double wm = 0.5 * (w_old[s] + w[s]);
    wb += Tb[k] * wm;
    wt += -F_[k] * r * wm + F_[k] * 0.5 * (v_old + v_);
    out_.T_brake_Nm[k] = std::fabs(Tb[k]);
    out_.T_brake_signed_Nm[k] = Tb[k];
  }
  if (clutch_locked_) wc_ = w[0];
  out_.work_engine_J += h * Te_applied * 0.5 * (wc_old + wc_);
  if (!clutch_locked_) {
    out_.work_clutch_J -= h * Tc * (0.5 * (wc_old + wc_) - 0.5 * (w_old[0] + w[0]));
  }
  out_.work_brake_J += h * wb;
  out_.work_tire_J += h * wt;
  out_.work_resistance_J += -h * R * 0.5 * (v_old + v_);
  out_.T_clutch_Nm = Tc;
  out_.T_governor_Nm = governor_Nm_;
  if (lock_up) {
    // The clutch locks up: crank and gearbox take their common momentum-conserving speed
    // (a plastic impact between nearly equal speeds; the loss is clutch dissipation).
    const double e0 = kinetic_energy_n<NS>();
    const double J0 = J_open_[0];
    omega_[0] = (J0 * omega_[0] + J_e_out_ * wc_) / (J0 + J_e_out_);
    set_clutch_locked(true);
    const ShaftVector wp = sets_[locks_].P * omega_;
    omega_ = wp;
    w = omega_.data();
    wc_ = w[0];
    out_.work_clutch_J -= e0 - kinetic_energy_n<NS>();
  }

  // Tires, staggered by half a step (see the header): the forces computed here act over the
  // next step, so they are taken at its middle t + h/2. The loads use the acceleration
  // extrapolated to then from the last two steps (2 a_new - a_old: no algebraic loop between
  // load transfer and tire forces, and second order where the previous step's acceleration
  // was first order), the friction the position x + v h / 2. The transient slips, which
  // live at the middles of the steps, relax over [t - h/2, t + h/2] toward the slip of the
  // new speeds (the midpoint of that interval) with the exponential of the relaxation at the
  // interval's mean relaxation length: second order, exact in steady state, and stable for
  // any relaxation length (sigma -> 0 gives the steady-state slip at once).
  const double a_new = (v_ - v_old) / h;
  compute_loads_n<NW>(2.0 * a_new - a_ + truck_.gravity_mps2 * sin_a_);
  const double vabs = std::max(std::fabs(v_), truck_.slip_min_speed_mps);
  const double hv = h * vabs;
  const double inv_v = 1.0 / vabs;
  const double inv_cx = 1.0 / truck_.tire_longitudinal_stiffness_Npm;
  const double x_force = x_ + 0.5 * h * v_;
  const auto relax = [hv, inv_v](double& kappa, double& sigma_last, double sigma,
                                 double slip_speed) noexcept {
    // exp(-z) as its (1, 2) Pade approximant (1 - z/3) / (1 + 2z/3 + z^2/6), third order
    // (relative error 1.2 % at z = 1, 1e-4 at z = 0.25), cut to 0 from z = 3 on (exp(-3) =
    // 0.05) where it would turn negative: the decay stays in [0, 1], so the scheme stays
    // exact in steady state and stable for any relaxation length, at a quarter of std::exp's
    // cost (four per step were 4 % of a closed loop).
    const double z = hv / (0.5 * (sigma_last + sigma));
    const double decay =
        z < 3.0 ? (1.0 - z * (1.0 / 3.0)) / (1.0 + z * (2.0 / 3.0 + z * (1.0 / 6.0))) : 0.0;
    sigma_last = sigma;
    const double steady = slip_speed * inv_v;
    kappa = steady + decay * (kappa - steady);
  };
  int loose = 0;
  double yaw = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double d = x_force + wheel_offset_m_[k];
    const Track track = wside_[k] == 0 ? Track::left : Track::right;
    const TrackPoint tp = road_.at(d, track);
    const double wk = w[wshaft_[k]];
    const double lo = d - half_patch_m_, hi = d + half_patch_m_;
    double mu_k = tp.mu;
    if (lo < start_m_ && hi > start_m_) {
      // The contact patch straddles the start of the section: the force is the patch's
      // mean, a share fa on the approach surface and 1 - fa on the section's (at the middle
      // of the patch's part there), so a friction step is crossed over the patch length.
      const double fa = (start_m_ - lo) / (2.0 * half_patch_m_);
      const TrackPoint ta = road_.at(lo, track);
      const TrackPoint ts = road_.at(0.5 * (start_m_ + hi), track);
      loose += (fa >= 0.5 ? ta.loose : ts.loose) ? 1 : 0;
      mu_k = fa * ta.mu + (1.0 - fa) * ts.mu;
      const double sigma =
          (fa * ta.B * ta.C * ta.mu + (1.0 - fa) * ts.B * ts.C * ts.mu) * Fz_[k] * inv_cx;
      relax(kappa_[k], sigma_[k], sigma, r * wk - v_);
      F_[k] = Fz_[k] * (fa * ta.mu * magic_formula_shape(ta.B, ta.C, ta.E, kappa_[k]) +
                        (1.0 - fa) * ts.mu * magic_formula_shape(ts.B, ts.C, ts.E, kappa_[k]));
    } else {
      loose += tp.loose ? 1 : 0;
      const double sigma = tp.B * tp.C * tp.mu * Fz_[k] * inv_cx;
      relax(kappa_[k], sigma_[k], sigma, r * wk - v_);
      F_[k] = tp.mu * Fz_[k] * magic_formula_shape(tp.B, tp.C, tp.E, kappa_[k]);
    }
    mu_[k] = mu_k;
    out_.slip[k] = kappa_[k];
    out_.mu[k] = mu_k;
    out_.omega_radps[k] = wk;
    out_.F_N[k] = F_[k];
    out_.Fz_N[k] = Fz_[k];
    yaw += (wside_[k] == 0 ? -F_[k] : F_[k]);
  }
  loose_ = loose;
  crr_ = crr_by_loose_[static_cast<std::size_t>(loose)];
  a_ = a_new;
  t_ += h;

  // Outputs (the per-wheel ones are written above).
  write_vehicle_outputs(yaw);
  out_.spring_energy_J = spring_J;
  out_.T_engine_Nm = Te_applied;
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
    const double dw = speed_difference(k);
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
    out_.T_engine_Nm = Te_applied;
    out_.engine_limit_Nm = limit;
  }
  if (!std::isfinite(v_) || !std::isfinite(omega_[0]) || !std::isfinite(wc_)) {
    return PlantStatus::non_finite;
  }
  if (v_ <= 0.0 || !(wc_ > 0.0)) return PlantStatus::stalled;
  return PlantStatus::ok;
}

void Plant::write_vehicle_outputs(double yaw_force_sum_N) noexcept {
  out_.t_s = t_;
  out_.x_m = x_;
  out_.v_mps = v_;
  out_.a_mps2 = a_;
  out_.n_wheels = nw_;
  out_.n_diffs = nd_;
  out_.yaw_moment_Nm = 0.5 * truck_.track_width_m * yaw_force_sum_N;
  out_.clutch_engaged = clutch_locked_;
  out_.clutch_released = releasing_;
  out_.locks = locks_;
  derived_stale_ = true;
}

double Plant::speed_difference(int k) const noexcept {
  // The dog clutch sits at the differential: its speed difference is that of the
  // differential-side nodes (= the wheel speeds with rigid shafts). The zero weights are
  // left out: adding +-0 to a sum that starts at +0 changes nothing.
  const auto kk = static_cast<std::size_t>(k);
  double dw = 0.0;
  for (int j = 0; j < dw_count_[kk]; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    dw += dw_nz_weight_[kk][jj] * omega_[wdiff_[static_cast<std::size_t>(dw_wheel_[kk][jj])]];
  }
  return dw;
}

double Plant::engine_speed_rpm() const noexcept {
  return wc_ * i_g_ * 60.0 / kTwoPi;
}

void Plant::write_derived_outputs() const noexcept {
  out_.engine_speed_rpm = engine_speed_rpm();
  out_.clutch_slip_radps = (wc_ - omega_[0]) * i_g_;
  out_.steer_wheel_speed_radps = v_ / truck_.wheel_radius_m;
  for (int k = 0; k < nd_; ++k)
    out_.speed_difference_radps[static_cast<std::size_t>(k)] = speed_difference(k);
  out_.kinetic_energy_J = kinetic_energy();
  derived_stale_ = false;
}

void Plant::update_outputs() noexcept {
  const int nw = nw_;
  double yaw = 0.0;
  for (int i = 0; i < nw; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out_.omega_radps[k] = omega_[wshaft_[k]];
    out_.F_N[k] = F_[k];
    out_.Fz_N[k] = Fz_[k];
    out_.mu[k] = mu_[k];
    out_.slip[k] = kappa_[k];
    yaw += (wside_[k] == 0 ? -F_[k] : F_[k]);
  }
  write_vehicle_outputs(yaw);
  out_.spring_energy_J = spring_energy();
}

}  // namespace difflock::plant
