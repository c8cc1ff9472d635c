// Design time of the control-allocation controller: the weighted pseudo-inverses of every
// subset of free inputs (SVD). The run-time step is in alloc.cpp.
#include "difflock/control/alloc.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace difflock::control {

namespace {

template <int N>
void fill(AllocMatrices<N>& c, const estimation::TransformedModel& m, const AllocTuning& t) {
  estimation::validate_model(m);
  c.B = m.B_t;
  c.G = m.G_t;
  c.gain = map_weights(N, t.bandwidth_radps[0], t.bandwidth_radps[1], t.bandwidth_radps[2]);
  Eigen::Matrix<double, 5, 1> w_inv_sqrt;
  w_inv_sqrt << 1.0 / std::sqrt(t.w_engine),
      Eigen::Matrix<double, 4, 1>::Constant(1.0 / std::sqrt(t.w_brake));
  const Eigen::VectorXd q_sqrt = map_weights(N, t.q[0], t.q[1], t.q[2]).cwiseSqrt();
  for (int mask = 0; mask < kAllocSubsets; ++mask) {
    // min ‖u_F‖²_W s.t. B_F u_F = v, and where v is out of reach the Q-weighted least
    // squares first: u_F = W^{-1/2} (Q^{1/2} B_F W^{-1/2})⁺ Q^{1/2} v.
    Eigen::MatrixXd Bw = Eigen::MatrixXd::Zero(N, 5);
    for (int i = 0; i < 5; ++i) {
      if ((mask >> i) & 1) Bw.col(i) = q_sqrt.asDiagonal() * c.B.col(i) * w_inv_sqrt(i);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Bw, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd s = svd.singularValues();
    const double tol = 1e-10 * (s.size() > 0 ? s(0) : 0.0);
    Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(5, N);
    for (int k = 0; k < s.size(); ++k) {
      if (s(k) > tol)
        pinv += svd.matrixV().col(k) * (1.0 / s(k)) * svd.matrixU().col(k).transpose();
    }
    c.P[static_cast<std::size_t>(mask)] = w_inv_sqrt.asDiagonal() * pinv * q_sqrt.asDiagonal();
  }
}

}  // namespace

AllocController::AllocController(const AllocTuning& tuning,
                                 const estimation::TransformedModel& open,
                                 const estimation::TransformedModel& locked) {
  fill<4>(cal_.open, open, tuning);
  fill<3>(cal_.locked, locked, tuning);
}

}  // namespace difflock::control
