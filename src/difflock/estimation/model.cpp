#include "difflock/estimation/model.hpp"

#include <cmath>
#include <vector>

#include <stdexcept>
#include <string>
#include "difflock/driveline/model.hpp"
#include "difflock/driveline/topology.hpp"

namespace difflock::estimation {

namespace {

void require_positive(double x, const char* name) {
  if (!(std::isfinite(x) && x > 0.0)) {
    throw std::invalid_argument(std::string("vehicle parameter ") + name +
                                " must be a finite number > 0, got " + std::to_string(x));
  }
}

}  // namespace

TransformedModel six_by_four_model(const VehicleParams& p, bool ia_locked) {
  require_positive(p.mass_kg, "mass_kg");
  require_positive(p.wheel_radius_m, "wheel_radius_m");
  require_positive(p.J_e_kgm2, "J_e_kgm2");
  require_positive(p.J_w_kgm2, "J_w_kgm2");
  require_positive(p.N_ia, "N_ia");
  require_positive(p.N_iw, "N_iw");
  require_positive(p.gravity_mps2, "gravity_mps2");
  require_positive(p.brake_capacity_Nm, "brake_capacity_Nm");

  const double N = p.N_ia * p.N_iw;
  const double Je_eqv = p.J_e_kgm2 * N * N;
  const double D = Je_eqv + 4.0 * p.J_w_kgm2;
  const double Jw = p.J_w_kgm2;
  const double r = p.wheel_radius_m;

  // Full open model, rows [avg, ia, iw_front, iw_rear].
  Eigen::MatrixXd B(4, kInputs);
  B << N / D, -1.0 / D, -1.0 / D, -1.0 / D, -1.0 / D,  //
      0.0, -0.5 / Jw, -0.5 / Jw, 0.5 / Jw, 0.5 / Jw,   //
      0.0, -1.0 / Jw, 1.0 / Jw, 0.0, 0.0,              //
      0.0, 0.0, 0.0, -1.0 / Jw, 1.0 / Jw;
  Eigen::Vector4d g(-4.0 * r / D, -r / Jw, -r / Jw, -r / Jw);
  Eigen::Matrix4d T;
  T << 0.25, 0.25, 0.25, 0.25,  //
      0.5, 0.5, -0.5, -0.5,     //
      1.0, -1.0, 0.0, 0.0,      //
      0.0, 0.0, 1.0, -1.0;
  const Eigen::Matrix4d W = T.inverse();

  TransformedModel m;
  m.ia_locked = ia_locked;
  if (!ia_locked) {
    m.B_t = B;
    m.G_t = g.asDiagonal();
    m.W = W;
    m.T = T;
    return m;
  }
  // IA locked: the ia row/column drop out (ω_ia ≡ 0 and F_ia is unobservable, (3.17)).
  const auto& keep = kLockedKeep;
  m.B_t.resize(3, kInputs);
  m.G_t = Eigen::MatrixXd::Zero(3, 3);
  m.W.resize(4, 3);
  m.T.resize(3, 4);
  for (int i = 0; i < 3; ++i) {
    m.B_t.row(i) = B.row(keep[i]);
    m.G_t(i, i) = g(keep[i]);
    m.W.col(i) = W.col(keep[i]);
    m.T.row(i) = T.row(keep[i]);
  }
  return m;
}

TransformedModel derived_six_by_four_model(const VehicleParams& p, bool ia_locked) {
  (void)six_by_four_model(p, ia_locked);  // same parameter checks
  auto spec = [](const char* name, double ratio, const char* a, const char* b) {
    driveline::DifferentialSpec s;
    s.name = name;
    s.ratio = ratio;
    s.out = {a, b};
    return s;
  };
  const driveline::Topology topo(
      "6x4", "ia",
      {spec("ia", p.N_ia, "iw_front", "iw_rear"), spec("iw_front", p.N_iw, "wheel1", "wheel2"),
       spec("iw_rear", p.N_iw, "wheel3", "wheel4")});
  driveline::LockSet locks;
  if (ia_locked) locks.set(*topo.find("ia"));
  driveline::ModelParams mp;
  mp.J_e = p.J_e_kgm2;
  mp.J_w = p.J_w_kgm2;
  mp.r = p.wheel_radius_m;
  const driveline::DrivelineModel d = driveline::derive_model(topo, locks, mp);
  if (!d.force_transform_exact) {
    throw std::invalid_argument("6x4 model: the transformed-force map is not exact");
  }
  TransformedModel m;
  m.ia_locked = ia_locked;
  m.B_t = d.B_tilde;
  m.G_t = d.G_tilde_forces;
  m.W = d.T_inv;
  m.T = d.T;
  validate_model(m);
  return m;
}

void validate_model(const TransformedModel& m) {
  const int n = m.states();
  const int expected = m.ia_locked ? kLockedStates : kOpenStates;
  if (n != expected || m.B_t.cols() != kInputs || m.G_t.rows() != n || m.G_t.cols() != n ||
      m.W.rows() != kWheels || m.W.cols() != n || m.T.rows() != n || m.T.cols() != kWheels) {
    throw std::invalid_argument("transformed model has wrong dimensions for the 6x4 (" +
                                std::string(m.ia_locked ? "IA locked" : "open") + ")");
  }
  if (!m.B_t.allFinite() || !m.G_t.allFinite() || !m.W.allFinite() || !m.T.allFinite()) {
    throw std::invalid_argument("transformed model has non-finite entries");
  }
}

}  // namespace difflock::estimation
