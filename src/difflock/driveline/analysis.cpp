#include "difflock/driveline/analysis.hpp"

#include <cmath>
#include <sstream>

namespace difflock::driveline {
namespace {

int need(const Topology& topo, const char* name) {
  const auto d = topo.find(name);
  if (!d) {
    throw InputError(
        {topo.name(), 0, "driveline"},
        std::string("coupling analysis needs a 6x4-shaped tree with differential '") + name + "'");
  }
  return *d;
}

}  // namespace

CouplingPoint coupling_at(const Topology& topo, double k, const ModelParams& base) {
  if (!(std::isfinite(k) && k > 0.0)) {
    std::ostringstream os;
    os << "k must be a number > 0, got " << k;
    throw InputError({"", 0, "k"}, os.str());
  }
  const int ia = need(topo, "ia");
  const int iw_front = need(topo, "iw_front");
  (void)need(topo, "iw_rear");
  // Wheel 1 must sit under iw_front; take the wheels as the thesis numbers them.
  const auto [w1_diff, w1_side] = topo.wheel_parent(0);
  if (w1_diff != iw_front || w1_side != 0 || topo.wheel_parent(1).first != iw_front ||
      topo.wheel_parent(2).first == iw_front) {
    throw InputError({topo.name(), 0, "driveline"},
                     "coupling analysis needs wheels 1, 2 on iw_front and 3 on the other axle");
  }
  const double n_total = total_ratios(topo)(0);
  ModelParams p = base;
  p.J_e = k * p.J_w / (n_total * n_total);
  CouplingPoint c;
  c.k = k;
  const DrivelineModel open = derive_model(topo, LockSet::none(), p);
  c.open_ratio = open.B(0, 2) / open.B(0, 1);
  LockSet ia_locked;
  ia_locked.set(ia);
  const DrivelineModel locked = derive_model(topo, ia_locked, p);
  c.locked_beta_ratio = locked.B(0, 2) / locked.B(0, 1);
  c.locked_delta_ratio = locked.B(0, 3) / locked.B(0, 1);
  return c;
}

std::vector<double> log_grid(double k_min, double k_max, int count) {
  if (!(k_min > 0.0 && k_max > k_min && count >= 2)) {
    throw InputError("log grid needs 0 < k_min < k_max and at least 2 points");
  }
  std::vector<double> k(static_cast<std::size_t>(count));
  const double a = std::log10(k_min);
  const double b = std::log10(k_max);
  for (int i = 0; i < count; ++i) {
    k[static_cast<std::size_t>(i)] = std::pow(10.0, a + (b - a) * i / (count - 1));
  }
  return k;
}

std::vector<CouplingPoint> coupling_curves(const Topology& topo, const std::vector<double>& k,
                                           const ModelParams& base) {
  std::vector<CouplingPoint> out;
  out.reserve(k.size());
  for (double x : k)
    out.push_back(coupling_at(topo, x, base));
  return out;
}

int numerical_rank(const Eigen::MatrixXd& a) {
  if (a.size() == 0) return 0;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a);
  const auto& s = svd.singularValues();
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s(i) > kRankTolerance * s(0)) ++rank;
  }
  return rank;
}

Eigen::VectorXd canonical_sign(const Eigen::VectorXd& v) {
  Eigen::VectorXd out = v / v.norm();
  // Round-off dust (|x| <= kNullDust of a unit vector) is printed as an exact zero.
  constexpr double kNullDust = 1e-13;
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    if (std::abs(out(i)) <= kNullDust) out(i) = 0.0;
  }
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    if (std::abs(out(i)) > 1e-12) {
      if (out(i) < 0.0) out = -out;
      break;
    }
  }
  return out;
}

Observability wheel_force_observability(const DrivelineModel& model) {
  const int n = model.n_wheels;
  const int nz = 2 * n;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(nz, nz);
  a.topRightCorner(n, n) = model.G;
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, nz);
  c.leftCols(n).setIdentity();
  Observability o;
  o.O.resize(static_cast<Eigen::Index>(nz) * n, nz);
  Eigen::MatrixXd block = c;
  for (int i = 0; i < nz; ++i) {
    o.O.middleRows(static_cast<Eigen::Index>(i) * n, n) = block;
    block = block * a;
  }
  // Scale the force columns so that r / J_w sized entries and the identity weigh alike
  // before ranking (the rank is invariant under column scaling).
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(nz);
  const double g_norm = model.G.norm();
  if (g_norm > 0.0) scale.tail(n).setConstant(std::sqrt(static_cast<double>(n)) / g_norm);
  const Eigen::MatrixXd scaled = o.O * scale.asDiagonal();
  o.rank = numerical_rank(scaled);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  const Eigen::MatrixXd v = svd.matrixV().rightCols(nz - o.rank);
  // Back to unscaled coordinates: O (D y) = 0 for y in null(scaled).
  o.null_space = scale.asDiagonal() * v;
  for (Eigen::Index j = 0; j < o.null_space.cols(); ++j) {
    o.null_space.col(j) = canonical_sign(o.null_space.col(j));
  }
  return o;
}

}  // namespace difflock::driveline
