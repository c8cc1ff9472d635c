#include "difflock/driveline/model.hpp"

#include <cmath>
#include <sstream>

namespace difflock::driveline {
namespace {

void check_positive(double x, const char* key) {
  if (!(std::isfinite(x) && x > 0.0)) {
    std::ostringstream os;
    os << "model parameter must be a number > 0, got " << x;
    throw InputError({"", 0, std::string("model.") + key}, os.str());
  }
}

}  // namespace

ModelParams params_from_config(const ConfigTable& t, const ModelParams& defaults) {
  ModelParams p = defaults;
  // The truck's ranges (truck.engine_inertia_kgm2 times a crawler gear squared,
  // truck.wheel_inertia_kgm2, truck.wheel_radius_m), with margin for other vehicles.
  p.J_e = t.number("J_e", p.J_e, NumberRule::above(0.0, 1e5, "50 kg m^2 x 25^2 at the output"));
  p.J_w = t.number("J_w", p.J_w, NumberRule::above(0.0, 1000.0, "one wheel end"));
  p.r = t.number("r", p.r, NumberRule::closed(0.1, 2.0, "a wheel radius"));
  t.finish();
  return p;
}

void to_config(const ModelParams& p, toml::table& table) {
  table.insert_or_assign("J_e", p.J_e);
  table.insert_or_assign("J_w", p.J_w);
  table.insert_or_assign("r", p.r);
}

Eigen::VectorXd total_ratios(const Topology& topo) {
  Eigen::VectorXd out(topo.n_wheels());
  for (int w = 0; w < topo.n_wheels(); ++w) {
    double n = 1.0;
    for (int d = topo.wheel_parent(w).first; d >= 0; d = topo.differential(d).parent) {
      n *= topo.differential(d).ratio;
    }
    out(w) = n;
  }
  return out;
}

DrivelineModel derive_model(const Topology& topo, const LockSet& locks, const ModelParams& p) {
  check_positive(p.J_e, "J_e");
  check_positive(p.J_w, "J_w");
  check_positive(p.r, "r");
  const int n = topo.n_wheels();
  const int ns = topo.n_shafts();

  DrivelineModel m;
  m.params = p;
  m.locks = locks;
  m.n_wheels = n;

  // Inertia and input maps in shaft coordinates.
  Eigen::VectorXd inertia = Eigen::VectorXd::Zero(ns);
  inertia(Topology::root_shaft()) = p.J_e;
  Eigen::MatrixXd tau_u = Eigen::MatrixXd::Zero(ns, n + 1);  // tau = tau_u u + tau_f F
  Eigen::MatrixXd tau_f = Eigen::MatrixXd::Zero(ns, n);
  tau_u(Topology::root_shaft(), 0) = 1.0;
  for (int w = 0; w < n; ++w) {
    const int s = topo.wheel_shaft(w);
    inertia(s) = p.J_w;
    tau_u(s, 1 + w) = -1.0;
    tau_f(s, w) = -p.r;
  }

  const Eigen::MatrixXd s = constraint_null_basis(topo, locks);
  const Eigen::MatrixXd reduced = s.transpose() * inertia.asDiagonal() * s;
  const Eigen::LLT<Eigen::MatrixXd> llt(reduced);
  if (llt.info() != Eigen::Success) {
    // Unreachable for a validated tree (every shaft is fixed by the wheels); kept as a guard.
    throw InputError("driveline '" + topo.name() + "': reduced inertia matrix is singular");
  }
  // Shaft accelerations per generalized torque: S (S^T M S)^-1 S^T.
  const Eigen::MatrixXd mobility = s * llt.solve(s.transpose());
  Eigen::MatrixXd wheel_rows(n, ns);
  for (int w = 0; w < n; ++w)
    wheel_rows.row(w) = mobility.row(topo.wheel_shaft(w));
  m.B = wheel_rows * tau_u;
  m.G = wheel_rows * tau_f;

  const Eigen::MatrixXd shaft_map = shafts_from_wheels(topo);
  m.engine_from_wheels = shaft_map.row(Topology::root_shaft()).transpose();

  // Transformed coordinates need the same total ratio to every wheel.
  const Eigen::VectorXd ratios = total_ratios(topo);
  if ((ratios.array() - ratios(0)).abs().maxCoeff() > kRatioConsistencyTolerance * ratios(0)) {
    std::ostringstream os;
    os << "driveline '" << topo.name()
       << "': the wheels have different total ratios to the transmission (";
    for (int w = 0; w < n; ++w)
      os << (w > 0 ? ", " : "") << "wheel" << w + 1 << " " << ratios(w);
    os << "), so they cannot all roll at one speed; the transformed model needs equal ratios";
    throw InputError({topo.name(), 0, "ratio"}, os.str());
  }

  // Branch average of a shaft: its speed divided by its speed when every wheel spins at 1.
  auto branch_average = [&](int shaft) -> Eigen::RowVectorXd {
    const Eigen::RowVectorXd row = shaft_map.row(shaft);
    return row / row.sum();
  };
  // Full (all differentials) transform; invertible (a Haar-like basis of the wheel space).
  Eigen::MatrixXd t_full(n, n);
  t_full.row(0) = branch_average(Topology::root_shaft());
  for (int d = 0; d < topo.n_differentials(); ++d) {
    t_full.row(1 + d) =
        branch_average(Topology::output_shaft(d, 0)) - branch_average(Topology::output_shaft(d, 1));
  }
  const Eigen::MatrixXd t_full_inv = t_full.inverse();

  std::vector<int> keep{0};
  m.state_names.push_back("avg");
  m.state_differential.push_back(-1);
  for (int d = 0; d < topo.n_differentials(); ++d) {
    if (locks.locked(d)) {
      if (topo.branch_wheels(d, 0).size() != topo.branch_wheels(d, 1).size()) {
        m.force_transform_exact = false;
      }
      continue;
    }
    keep.push_back(1 + d);
    m.state_names.push_back(topo.differential(d).name);
    m.state_differential.push_back(d);
  }
  m.n_states = static_cast<int>(keep.size());
  m.T.resize(m.n_states, n);
  m.T_inv.resize(n, m.n_states);
  for (int i = 0; i < m.n_states; ++i) {
    m.T.row(i) = t_full.row(keep[static_cast<std::size_t>(i)]);
    m.T_inv.col(i) = t_full_inv.col(keep[static_cast<std::size_t>(i)]);
  }
  m.B_tilde = m.T * m.B;
  m.G_tilde = m.T * m.G;
  m.G_tilde_forces = m.G_tilde * m.T_inv;
  return m;
}

}  // namespace difflock::driveline
